// How much memory this process may use (the machine's physical memory, or the cgroup's limit
// or what the address-space limit, ulimit -v, leaves when that is smaller), used to refuse a run
// that could only end in an allocation failure or the OOM killer; and allocation failures at
// the large allocation sites as one line.
#pragma once

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <fstream>
#include <new>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

#include "common/error.hpp"

namespace tvvr {

// A "Name:   123 kB" field of /proc/self/status, in bytes; 0 when unknown.
inline std::uint64_t status_bytes(std::string_view field) {
    std::ifstream in("/proc/self/status");
    for (std::string line; std::getline(in, line);)
        if (line.size() > field.size() && line.compare(0, field.size(), field) == 0 && line[field.size()] == ':') {
            std::uint64_t kb = 0;
            const char* p = line.c_str() + field.size() + 1;
            while (*p == ' ' || *p == '\t') ++p;
            std::from_chars(p, line.c_str() + line.size(), kb);
            return kb * 1024;
        }
    return 0;
}

// The address space this process already uses (VmSize), 0 when unknown.
inline std::uint64_t address_space_in_use() { return status_bytes("VmSize"); }

// The memory this process has resident now (VmRSS) and at most so far (VmHWM, the peak
// resident set: what a memory-capped batch node's limit is checked against); 0 when unknown.
inline std::uint64_t resident_bytes() { return status_bytes("VmRSS"); }
inline std::uint64_t peak_resident_bytes() { return status_bytes("VmHWM"); }

inline std::uint64_t usable_memory_bytes() {
    const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
    std::uint64_t bytes = pages > 0 && page > 0 ? static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(page) : UINT64_MAX;
    // cgroup v2: "max" or a number of bytes.
    std::ifstream in("/sys/fs/cgroup/memory.max");
    std::string text;
    if (in >> text) {
        std::uint64_t limit = 0;
        const auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), limit);
        if (ec == std::errc{} && p == text.data() + text.size() && limit > 0) bytes = std::min(bytes, limit);
    }
    rlimit as{};
    if (getrlimit(RLIMIT_AS, &as) == 0 && as.rlim_cur != RLIM_INFINITY) {
        // Under ulimit -v what the process has mapped already (code, libraries) is spent.
        const std::uint64_t used = address_space_in_use();
        bytes = std::min<std::uint64_t>(bytes, as.rlim_cur > used ? as.rlim_cur - used : 0);
    }
    return bytes;
}

// Whether the address space is limited (ulimit -v): thread stacks then count in full.
inline bool address_space_limited() {
    rlimit as{};
    return getrlimit(RLIMIT_AS, &as) == 0 && as.rlim_cur != RLIM_INFINITY;
}

// Runs `allocate` and turns its allocation failure into one line naming what the memory was
// for and how much: "not enough memory for the voxels of a brick: 123456 bytes". The large
// allocations of a run (read buffers, bricks, images, decoded steps) go through here; sizes are
// checked against the machine before a run, so this is what is left (ulimit -v, other
// processes taking memory meanwhile).
template <class F>
decltype(auto) allocating(std::string_view what, std::uint64_t bytes, F&& allocate) {
    try {
        return std::forward<F>(allocate)();
    } catch (const std::bad_alloc&) {
        throw error("not enough memory for " + std::string(what) + ": " + std::to_string(bytes) + " bytes");
    } catch (const std::length_error&) {
        throw error("not enough memory for " + std::string(what) + ": " + std::to_string(bytes) + " bytes");
    }
}

}  // namespace tvvr
