// How much memory this process may use: the machine's physical memory, or the cgroup's limit or
// the address-space limit (ulimit -v) when that is smaller. Used to refuse a run that could only end in an allocation failure or the OOM killer.
#pragma once

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <fstream>
#include <string>

namespace tvvr {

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
    if (getrlimit(RLIMIT_AS, &as) == 0 && as.rlim_cur != RLIM_INFINITY)
        bytes = std::min<std::uint64_t>(bytes, as.rlim_cur);
    return bytes;
}

}  // namespace tvvr
