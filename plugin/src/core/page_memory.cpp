#include "pyre/core/page_memory.hpp"

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <new>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#include <unistd.h>
#endif
#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace pyre::detail {

namespace {
constexpr std::uintptr_t huge_page_bytes = std::uintptr_t(2) << 20;
// Below this a buffer spans too few huge pages to be worth a system call.
constexpr std::size_t min_advised_bytes = 4 * huge_page_bytes;
// glibc's documented default M_TOP_PAD, and the ceiling of its dynamic mmap threshold
// on 64-bit systems (DEFAULT_MMAP_THRESHOLD_MAX).
constexpr int glibc_default_top_pad = 128 * 1024;
constexpr int glibc_max_mmap_threshold = 32 * 1024 * 1024;
}  // namespace

// PYRE_PLAIN_MALLOC (sanitizer builds): plain malloc, no advice, no prefaulting, no
// heap reservation, so that the sanitizer's allocator sees every buffer.
void advise_huge_pages(void* p, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE) && !defined(PYRE_PLAIN_MALLOC)
    if (!p || bytes < min_advised_bytes) return;
    const auto begin = reinterpret_cast<std::uintptr_t>(p);
    const std::uintptr_t lo = (begin + huge_page_bytes - 1) & ~(huge_page_bytes - 1);
    const std::uintptr_t hi = (begin + bytes) & ~(huge_page_bytes - 1);
    if (hi > lo) ::madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
#else
    (void)p;
    (void)bytes;
#endif
}

void* allocate_huge_page_aligned(std::size_t bytes) {
    void* p = nullptr;
#if !defined(PYRE_PLAIN_MALLOC)
    if (bytes >= min_advised_bytes) {
        const std::size_t rounded = (bytes + huge_page_bytes - 1) & ~std::size_t(huge_page_bytes - 1);
        if (::posix_memalign(&p, huge_page_bytes, rounded) != 0) throw std::bad_alloc();
        advise_huge_pages(p, rounded);
        return p;
    }
#endif
    p = std::malloc(bytes == 0 ? 1 : bytes);
    if (!p) throw std::bad_alloc();
    return p;
}

void prefault_huge_pages(void* p, std::size_t bytes) {
    advise_huge_pages(p, bytes);
#if defined(__linux__) && defined(MADV_POPULATE_WRITE) && !defined(PYRE_PLAIN_MALLOC)
    if (!p || bytes < min_advised_bytes) return;
    constexpr std::uintptr_t small_page_bytes = 4096;
    const auto begin = reinterpret_cast<std::uintptr_t>(p);
    const std::uintptr_t lo = begin & ~(small_page_bytes - 1);
    const std::uintptr_t hi = begin + bytes;
    // One chunk per huge page (the partial ones at either end included).
    const std::uintptr_t first = lo & ~(huge_page_bytes - 1);
    const long chunks = static_cast<long>((hi - first + huge_page_bytes - 1) / huge_page_bytes);
#pragma omp parallel for schedule(static)
    for (long c = 0; c < chunks; ++c) {
        const std::uintptr_t page = first + static_cast<std::uintptr_t>(c) * huge_page_bytes;
        const std::uintptr_t a = std::max(lo, page);
        const std::uintptr_t b = std::min(hi, page + huge_page_bytes);
        // A hint like the advice: on failure (older kernels) pages fault on first touch.
        ::madvise(reinterpret_cast<void*>(a), b - a, MADV_POPULATE_WRITE);
    }
#endif
}

void share_one_malloc_arena() {
#if defined(__GLIBC__) && !defined(PYRE_PLAIN_MALLOC)
    mallopt(M_ARENA_MAX, 1);
#endif
}

HeapReservation::HeapReservation(std::size_t bytes, std::size_t prefault_bytes) {
#if defined(__GLIBC__) && defined(__linux__) && !defined(PYRE_PLAIN_MALLOC)
    if (bytes < min_advised_bytes || bytes > std::size_t(std::numeric_limits<int>::max()) / 2)
        return;
    // The next heap growth adds `bytes` beyond what it needs, and trimming keeps as much.
    if (mallopt(M_TOP_PAD, static_cast<int>(bytes)) != 1) return;
    active_ = true;
    // Blocks up to glibc's mmap ceiling come from the heap too (mmap would fault them in
    // afresh, page by page): the value the destructor leaves in place anyway.
    mallopt(M_MMAP_THRESHOLD, glibc_max_mmap_threshold);
    // Force that growth now: small blocks (below the mmap threshold, so from the heap)
    // until the break moves, then advise the new region before anything touches it.
    char* const before = static_cast<char*>(::sbrk(0));
    if (before == reinterpret_cast<char*>(-1)) return;
    constexpr std::size_t block_bytes = 32 * 1024;
    constexpr std::size_t max_blocks = 4096;
    std::vector<void*> blocks;
    blocks.reserve(max_blocks);
    while (static_cast<char*>(::sbrk(0)) == before && blocks.size() < max_blocks) {
        void* block = std::malloc(block_bytes);
        if (!block) break;
        blocks.push_back(block);
    }
    char* const after = static_cast<char*>(::sbrk(0));
    if (after > before) {
        const auto grown = static_cast<std::size_t>(after - before);
        advise_huge_pages(before, grown);
        prefault_huge_pages(before, std::min(prefault_bytes, grown));
    }
    for (void* block : blocks) std::free(block);
#else
    (void)bytes;
    (void)prefault_bytes;
#endif
}

HeapReservation::~HeapReservation() {
#if defined(__GLIBC__) && defined(__linux__)
    if (!active_) return;
    mallopt(M_TOP_PAD, glibc_default_top_pad);
    // mallopt switched off glibc's dynamic mmap threshold, which would otherwise rise to
    // the largest block freed so far and keep buffers that are allocated and freed over
    // and over (image encoders, zlib) on the heap instead of fresh mappings, faulted in
    // anew each time. Set it, and the trim threshold that goes with it, to the values
    // that adjustment tends to for large buffers.
    mallopt(M_MMAP_THRESHOLD, glibc_max_mmap_threshold);
    mallopt(M_TRIM_THRESHOLD, 2 * glibc_max_mmap_threshold);
#endif
}

}  // namespace pyre::detail
