// Listing a directory with readdir: std::filesystem::directory_iterator allocates inside
// noexcept code, so a failed allocation while iterating is std::terminate, not an error (the
// allocation-failure tests found it in the output directory's manifest check at the end of a run).
#pragma once

#include <dirent.h>

#include <filesystem>
#include <string_view>

namespace tvvr {

// Calls f with each name in `dir` but . and ..; false when `dir` cannot be opened (errno says
// why). An exception from f propagates, the directory closed.
template <class F>
bool for_each_name(const std::filesystem::path& dir, F&& f) {
    DIR* d = ::opendir(dir.c_str());
    if (d == nullptr) return false;
    struct closer {
        DIR* d;
        ~closer() { ::closedir(d); }
    } const close_it{d};
    while (const dirent* e = ::readdir(d)) {
        const std::string_view n(e->d_name);
        if (n != "." && n != "..") f(n);
    }
    return true;
}

}  // namespace tvvr
