// Writing a file so that it appears only complete: a temporary name in the same directory, then rename.
#pragma once

#include <filesystem>
#include <functional>
#include <system_error>

#include "common/error.hpp"

namespace tvvr::output {

// Calls write(tmp) with ".NAME.tmp" next to `path`, then renames it to `path` (atomic within a
// directory). On failure the temporary is removed and the error rethrown.
inline void write_via_temporary(const std::filesystem::path& path, const std::function<void(const std::filesystem::path&)>& write) {
    const auto tmp = path.parent_path() / ("." + path.filename().string() + ".tmp");
    try {
        write(tmp);
    } catch (...) {
        std::error_code ignore;
        std::filesystem::remove(tmp, ignore);
        throw;
    }
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    if (ec) {
        std::filesystem::remove(tmp, ec);
        throw error(path.string() + ": cannot rename the finished frame into place: " + ec.message());
    }
}

}  // namespace tvvr::output
