// Large buffers on 2 MiB boundaries, advised as transparent huge pages: one page fault per 2 MiB
// instead of 512, and 8 TLB entries for a 16 MiB buffer instead of 4096. On the VMs tvvr is
// measured on a 4 KiB fault costs several microseconds (a 16-step job took 23 000 of them, a
// third of its CPU time), so every buffer of a step (read-ahead, brick cuts, voxel words) is
// mapped this way.
#pragma once

#include <malloc.h>
#include <sys/mman.h>

#include <cstddef>
#include <cstdint>
#include <array>
#include <mutex>
#include <new>
#include <utility>

#include "common/memory.hpp"

namespace tvvr {

inline constexpr std::size_t huge_page_bytes = std::size_t{2} << 20;

inline constexpr std::size_t small_page_bytes = std::size_t{4} << 10;

inline std::size_t round_up_small(std::size_t bytes) { return (bytes + small_page_bytes - 1) & ~(small_page_bytes - 1); }

// `bytes` a multiple of small_page_bytes, the start on a 2 MiB boundary: the whole 2 MiB extents
// are huge pages, a tail of less than 2 MiB (the mapping ends there) ordinary pages, of which only
// those touched are zeroed. Mappings rounded up to whole huge pages had the kernel zero the rest
// of the last one too: 1.9 MB of each 4.3 MB brick cut of a 128^3 step in two, and on the VMs
// measured here a fresh megabyte costs about 1.2 ms of CPU. Throws std::bad_alloc when the
// mapping fails.
inline void* map_huge(std::size_t bytes) {
    constexpr std::size_t align = huge_page_bytes;
    // Over-map by one huge page and trim, so the buffer starts on a 2 MiB boundary.
    void* raw = ::mmap(nullptr, bytes + align, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (raw == MAP_FAILED) throw std::bad_alloc();
    const auto start = reinterpret_cast<std::uintptr_t>(raw);
    const std::uintptr_t aligned = (start + align - 1) & ~(align - 1);
    if (aligned > start) ::munmap(raw, aligned - start);
    const std::uintptr_t end = start + bytes + align, used_end = aligned + bytes;
    if (end > used_end) ::munmap(reinterpret_cast<void*>(used_end), end - used_end);
    // Advice only: without THP (or with it off) the buffer is ordinary pages.
    ::madvise(reinterpret_cast<void*>(aligned), bytes, MADV_HUGEPAGE);
    return reinterpret_cast<void*>(aligned);
}

inline void unmap_huge(void* p, std::size_t bytes) noexcept { ::munmap(p, bytes); }

// Freed heap memory stays in the process for the next step's buffers of the same sizes (partial
// images, composite pieces, frames): glibc's default maps blocks of 128 KiB and more fresh and
// trims freed heap tops, so a step pays its page faults again. Fixed thresholds also stop glibc's
// dynamic ones from moving with the first frees. Measured on the 16-step job: about 700 fewer
// faults (7.0 -> 6.3 thousand), inside the noise of its wall time. Called once, before threads.
inline void keep_freed_memory() noexcept {
    (void)::mallopt(M_MMAP_THRESHOLD, 32 << 20);
    (void)::mallopt(M_TRIM_THRESHOLD, 256 << 20);
}

// A few freed mappings kept for the next buffer of the same size (io::aligned_buffer: the brick
// cuts and read buffers of every step have the same sizes): a fresh huge page is zeroed by the
// kernel on its first touch, 8 % of the CPU time of a 16-step job with two bricks a step. Not
// under a limited address space (ulimit -v), where kept mappings would count against the limit.
namespace huge_detail {
struct mapping_cache {
    std::mutex m;
    std::array<std::pair<void*, std::size_t>, 8> kept{};
    const bool enabled = !address_space_limited();
};
inline mapping_cache& cache() {
    static mapping_cache c;
    return c;
}
}  // namespace huge_detail

inline void* map_huge_reused(std::size_t bytes) {
    auto& c = huge_detail::cache();
    if (c.enabled) {
        const std::lock_guard lock(c.m);
        for (auto& k : c.kept)
            if (k.first != nullptr && k.second == bytes) return std::exchange(k.first, nullptr);
    }
    return map_huge(bytes);
}

inline void unmap_huge_reused(void* p, std::size_t bytes) noexcept {
    auto& c = huge_detail::cache();
    if (c.enabled) {
        try {
            const std::lock_guard lock(c.m);
            for (auto& k : c.kept)
                if (k.first == nullptr) {
                    k = {p, bytes};
                    return;
                }
        } catch (...) {  // a lock that fails: the mapping goes back to the kernel
        }
    }
    unmap_huge(p, bytes);
}

}  // namespace tvvr
