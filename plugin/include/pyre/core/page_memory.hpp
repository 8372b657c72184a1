#pragma once
// Fewer page faults when large buffers are first touched (Linux). Touching fresh memory
// faults once per 4 KiB page, and on a virtual machine a fault is dear: the render
// cache of a large medium and the trees it is read from fault tens of thousands of
// times. Transparent huge pages (2 MiB) take 512 times fewer. Elsewhere, or where the kernel declines, these
// are no-ops and memory behaves as usual.
#include <cstddef>

namespace pyre::detail {

// Asks the kernel to back the 2 MiB-aligned part of [p, p + bytes) with huge pages when
// it is first touched. A hint: contents and validity are unaffected.
void advise_huge_pages(void* p, std::size_t bytes);

// `bytes` of uninitialised memory, released with std::free. From min_advised_bytes
// (8 MiB) up it is aligned to 2 MiB, rounded up to whole huge pages and advised as them,
// so that no part of it faults in 4 KiB at a time. Throws std::bad_alloc.
void* allocate_huge_page_aligned(std::size_t bytes);

// advise_huge_pages, then faults the pages of [p, p + bytes) in now, split over the
// OpenMP threads (the kernel zeroes fresh pages; this spreads that work over the cores).
// Contents are unaffected: pages already present keep theirs, fresh ones read as zero.
void prefault_huge_pages(void* p, std::size_t bytes);

// Process-wide, glibc only: from now on every thread allocates from the main heap (one
// malloc arena), so that a HeapReservation serves worker threads too; their own arenas
// would grow in fresh 4 KiB pages. For command-line processes whose threads allocate
// little (one lock for all).
void share_one_malloc_arena();

// Process-wide, glibc only: while alive, the malloc heap holds `bytes` more, grown at
// once and advised as huge pages, its first `prefault_bytes` faulted in up front over
// all cores, so a burst of allocations (the leaf buffers of a VDB tree being read, the
// simulator's grids) lands on huge pages already there; blocks up to 32 MiB are taken
// from the heap rather than mapped one by one. On destruction malloc's top pad returns to
// glibc's default (128 KiB); mallopt turns glibc's dynamic mmap threshold off for good,
// so the mmap and trim thresholds are then fixed at the values it tends to for large
// buffers (32 MiB, 64 MiB). For command-line processes.
class HeapReservation {
  public:
    HeapReservation(std::size_t bytes, std::size_t prefault_bytes);
    ~HeapReservation();
    HeapReservation(const HeapReservation&) = delete;
    HeapReservation& operator=(const HeapReservation&) = delete;

  private:
    bool active_ = false;
};

}  // namespace pyre::detail
