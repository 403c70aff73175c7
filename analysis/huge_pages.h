// Large arrays that the answer loader fills are asked to live on 2 MB pages (Linux transparent
// huge pages in `madvise` mode, Debian's default). Why: every first touch of a 4 KB page is a
// page fault, and on a virtual machine a fault is expensive: touching 32 MB of fresh memory
// took 75-86 ms CPU with 4 KB pages and 2-44 ms with 2 MB pages on the development VM, and a
// 1M-answer load touches about 70 MB (answers, stimuli, id index). The advice covers the
// 2 MB-aligned interior of the range and must come before the memory is first written;
// elsewhere it is a no-op.
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace percal::analysis {

inline void AdviseHugePages(const void* data, size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr uintptr_t kHugePage = uintptr_t{2} << 20;
  const uintptr_t begin = (reinterpret_cast<uintptr_t>(data) + kHugePage - 1) & ~(kHugePage - 1);
  const uintptr_t end = (reinterpret_cast<uintptr_t>(data) + bytes) & ~(kHugePage - 1);
  if (end > begin) ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);  // advice: failure is harmless
#else
  (void)data, (void)bytes;
#endif
}

// v.reserve(n), the new storage advised onto huge pages before the elements move into it.
template <class T>
void ReserveOnHugePages(std::vector<T>& v, size_t n) {
  if (n <= v.capacity()) return;
  std::vector<T> grown;
  grown.reserve(n);
  AdviseHugePages(grown.data(), grown.capacity() * sizeof(T));
  for (T& x : v) grown.push_back(std::move(x));
  v.swap(grown);
}

// v.push_back(x), growing by doubling onto huge pages.
template <class T, class U>
void PushBackOnHugePages(std::vector<T>& v, U&& x) {
  if (v.size() == v.capacity()) ReserveOnHugePages(v, v.capacity() < 1024 ? 1024 : 2 * v.capacity());
  v.push_back(std::forward<U>(x));
}

}  // namespace percal::analysis
