// Reading a control file (a manifest, a metrics CSV, a colour map, a camera path, a calibration
// cache) whole, with a bound: what tvvr reads that is not volume data. Such a name may be a
// FIFO (the open would block until a writer came), a device (/dev/zero never ends) or a file of
// gigabytes; each is one line at once here, before any memory is spent on it.
#pragma once

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>

#include "common/error.hpp"

namespace tvvr {

// The limits, one per kind of control file (docs/testing.md lists them with their tests).
inline constexpr std::size_t manifest_limit_bytes = std::size_t{1} << 20;    // tvvr_run.json
inline constexpr std::size_t json_limit_bytes = std::size_t{64} << 20;       // --tf, --camera-path
inline constexpr std::size_t csv_limit_bytes = std::size_t{256} << 20;       // metrics, calibration

// "1 MiB", "64 MiB": the limit as the error line shows it.
inline std::string size_text(std::size_t bytes) {
    if (bytes % (std::size_t{1} << 30) == 0) return std::to_string(bytes >> 30) + " GiB";
    if (bytes % (std::size_t{1} << 20) == 0) return std::to_string(bytes >> 20) + " MiB";
    return std::to_string(bytes) + " bytes";
}

// The whole of `path` when it is a regular file of at most `limit` bytes. Opened with O_NONBLOCK
// (a FIFO opens at once instead of waiting for a writer) and checked with fstat on the open
// descriptor, so the file checked is the file read; then at most limit + 1 bytes are read, so a
// file that grows meanwhile cannot run past the limit. Throws tvvr::error
// "PATH: <problem>, expected WHAT" (`what`: "a tvvr run manifest").
inline std::string read_control_file(const std::filesystem::path& path, std::size_t limit, const std::string& what) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
    if (fd < 0) throw error(path.string() + ": cannot open " + what + ": " + std::strerror(errno));
    struct closer {
        int fd;
        ~closer() { ::close(fd); }
    } const close_it{fd};
    struct stat st {};
    if (::fstat(fd, &st) != 0) throw error(path.string() + ": cannot read " + what + ": " + std::strerror(errno));
    if (S_ISDIR(st.st_mode)) throw error(path.string() + ": is a directory, expected " + what);
    if (!S_ISREG(st.st_mode)) throw error(path.string() + ": is not a regular file (a FIFO, socket or device), expected " + what);
    auto too_large = [&] {
        return error(path.string() + ": larger than " + size_text(limit) + ", the limit for " + what);
    };
    if (static_cast<std::uint64_t>(st.st_size) > limit) throw too_large();
    std::string text(static_cast<std::size_t>(st.st_size), '\0');
    std::size_t done = 0;
    for (;;) {
        if (done == text.size()) {
            if (text.size() > limit) throw too_large();
            text.resize(std::min(limit + 1, text.size() + 4096));  // grown since the fstat, or /proc
            if (done == text.size()) throw too_large();
        }
        const ssize_t n = ::read(fd, text.data() + done, text.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) throw error(path.string() + ": cannot read " + what + ": " + std::strerror(errno));
        if (n == 0) break;
        done += static_cast<std::size_t>(n);
    }
    text.resize(done);
    return text;
}

}  // namespace tvvr
