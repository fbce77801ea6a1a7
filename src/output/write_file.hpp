// Writing a file so that it appears only complete: a temporary name in the same directory, then rename.
#pragma once

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <span>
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

// Writes `bytes` to `path` with checked POSIX writes (short writes continued, EINTR retried)
// and a checked close, so that a full disk is an error here and never a short file that
// looks complete. Throws tvvr::error naming `shown` (the frame's final name) and the problem.
inline void write_bytes_checked(const std::filesystem::path& path, std::span<const std::byte> bytes,
                                const std::filesystem::path& shown) {
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) throw error(shown.string() + ": cannot create: " + std::strerror(errno));
    std::size_t done = 0;
    while (done < bytes.size()) {
        const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            const int e = n < 0 ? errno : ENOSPC;
            ::close(fd);
            throw error(shown.string() + ": cannot write: " + std::strerror(e));
        }
        done += static_cast<std::size_t>(n);
    }
    if (::close(fd) != 0) throw error(shown.string() + ": cannot write: " + std::strerror(errno));
}

}  // namespace tvvr::output
