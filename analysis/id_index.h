// Dense indices for string ids (participants, HITs, stimuli) while loading answers: id ->
// 0, 1, 2, ... in order of first appearance. The keys live in the caller's `names` vector
// (names[index] is the id); the table holds (hash, index, key) slots, open addressing with
// linear probing. A key of up to kInlineKey bytes is also stored in its slot, so a lookup
// touches one cache line: with 100k stimuli the table is far larger than the caches, and the
// second random access (to names[index]) cost as much as the first.
//
//   const uint64_t h = IdIndex::Hash(id);
//   index.Prefetch(h);                          // start the memory access early ...
//   ...                                         // ... other work on the row ...
//   const int32_t k = index.Intern(id, h, names, &inserted);
#pragma once

#include <cstdint>
#include <cstring>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "analysis/huge_pages.h"

namespace percal::analysis {

class IdIndex {
 public:
  static constexpr size_t kInlineKey = 19;  // a slot is 32 bytes: two to a cache line

  static uint64_t Hash(std::string_view key) { return std::hash<std::string_view>{}(key); }

  // Hints that `hash` is looked up soon.
  void Prefetch(uint64_t hash) const {
    if (!slots_.empty()) __builtin_prefetch(&slots_[hash & mask_]);
  }

  // The index of `key` (whose Hash is `hash`) in `names`; a new key is appended to `names`
  // (inserted = true). `names` must be the same vector at every call, and grow only through this.
  int32_t Intern(std::string_view key, uint64_t hash, std::vector<std::string>& names, bool* inserted) {
    if (2 * (names.size() + 1) > slots_.size()) Grow();
    for (size_t s = hash & mask_;; s = (s + 1) & mask_) {
      Slot& slot = slots_[s];
      if (slot.index < 0) {
        slot.hash = hash;
        slot.index = static_cast<int32_t>(names.size());
        slot.length = static_cast<uint8_t>(key.size() <= kInlineKey ? key.size() : kInlineKey + 1);
        if (key.size() <= kInlineKey) std::memcpy(slot.key, key.data(), key.size());
        names.emplace_back(key);
        *inserted = true;
        return slot.index;
      }
      if (slot.hash == hash && Matches(slot, key, names)) {
        *inserted = false;
        return slot.index;
      }
    }
  }
  int32_t Intern(std::string_view key, std::vector<std::string>& names, bool* inserted) {
    return Intern(key, Hash(key), names, inserted);
  }

 private:
  struct Slot {
    uint64_t hash = 0;
    int32_t index = -1;   // -1: empty
    uint8_t length = 0;   // the key's length when inline, kInlineKey + 1 when not
    char key[kInlineKey] = {};
  };
  static_assert(sizeof(Slot) == 32);

  static bool Matches(const Slot& slot, std::string_view key, const std::vector<std::string>& names) {
    if (slot.length <= kInlineKey) return key.size() == slot.length && std::memcmp(slot.key, key.data(), key.size()) == 0;
    return names[slot.index] == key;
  }

  void Grow() {
    std::vector<Slot> old;
    old.swap(slots_);
    const size_t n = old.empty() ? 1024 : 2 * old.size();
    ReserveOnHugePages(slots_, n);  // before assign() first writes it (huge_pages.h)
    slots_.assign(n, Slot{});
    mask_ = slots_.size() - 1;
    for (const Slot& slot : old) {
      if (slot.index < 0) continue;
      size_t s = slot.hash & mask_;
      while (slots_[s].index >= 0) s = (s + 1) & mask_;
      slots_[s] = slot;
    }
  }

  std::vector<Slot> slots_;  // a power of two, at most half full
  size_t mask_ = 0;
};

}  // namespace percal::analysis
