// Large buffers filled once (millions of cuts) cost a page fault per 4 kB page on first touch,
// which on a virtual machine is most of the time spent filling them. Asking the kernel for
// transparent huge pages (2 MB, where it allows them: /sys/kernel/mm/transparent_hugepage) takes
// that down 512-fold. Advice only: nothing changes where the kernel declines it.
#pragma once

#include <cstddef>
#include <vector>

namespace sbmpd {

// madvise(MADV_HUGEPAGE) on the whole 2 MB pages inside [data, data + bytes); ignored when that
// is less than one such page or the system has no transparent huge pages.
void AdviseHugePages(void* data, size_t bytes);

// `v`'s capacity made at least `n` elements and advised as above (before it is filled).
template <typename T>
void ReserveHuge(std::vector<T>& v, size_t n) {
  v.reserve(n);
  AdviseHugePages(v.data(), v.capacity() * sizeof(T));
}

}  // namespace sbmpd
