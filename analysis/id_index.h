// Dense indices for string ids (participants, HITs, stimuli) while loading answers: id ->
// 0, 1, 2, ... in order of first appearance. The keys live in the caller's `names` vector
// (names[index] is the id), the table holds only (hash, index) slots, open addressing with
// linear probing: a lookup touches one slot and one name, where a node-based
// std::unordered_map touches a bucket, a node and a separately stored key.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace percal::analysis {

class IdIndex {
 public:
  // The index of `key` in `names`; a new key is appended to `names` (inserted = true).
  // `names` must be the same vector at every call, and grow only through this.
  int32_t Intern(std::string_view key, std::vector<std::string>& names, bool* inserted) {
    if (2 * (names.size() + 1) > slots_.size()) Grow();
    const uint64_t hash = std::hash<std::string_view>{}(key);
    for (size_t s = hash & mask_;; s = (s + 1) & mask_) {
      Slot& slot = slots_[s];
      if (slot.index < 0) {
        slot = {hash, static_cast<int32_t>(names.size())};
        names.emplace_back(key);
        *inserted = true;
        return slot.index;
      }
      if (slot.hash == hash && names[slot.index] == key) {
        *inserted = false;
        return slot.index;
      }
    }
  }

 private:
  struct Slot {
    uint64_t hash = 0;
    int32_t index = -1;  // -1: empty
  };
  void Grow() {
    std::vector<Slot> old;
    old.swap(slots_);
    slots_.assign(old.empty() ? 1024 : 2 * old.size(), Slot{});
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
