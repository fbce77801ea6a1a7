// Writing a file so that it appears only complete: checked POSIX writes to a temporary name in
// the same directory, then rename; on any failure the temporary is removed. Every tvvr output
// (frames, CSVs, NRRD steps, bricked stores, manifests) is written through here.
#pragma once

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <functional>
#include <initializer_list>
#include <span>
#include <string>
#include <string_view>
#include <system_error>

#include "common/error.hpp"
#include "common/out_of_memory.hpp"
#include "common/stop_signal.hpp"

namespace tvvr {

// The temporary that write_via_temporary uses for `path`: ".NAME.tmp" in the same directory.
inline std::filesystem::path temporary_for(const std::filesystem::path& path) {
    return path.parent_path() / ("." + path.filename().string() + ".tmp");
}

// Calls write(tmp) with temporary_for(path), then renames it to `path` (atomic within a
// directory). On failure the temporary is removed and the error rethrown; a failed rename
// reports the rename's own errno. While it is written, the last net for memory
// (common/out_of_memory.hpp) removes it too, if the process has to end meanwhile.
inline void write_via_temporary(const std::filesystem::path& path, const std::function<void(const std::filesystem::path&)>& write) {
    const auto tmp = temporary_for(path);
    const temporary_in_flight in_flight(tmp);
    try {
        const temporary_being_written writing;
        write(tmp);
    } catch (...) {
        std::error_code ignore;
        std::filesystem::remove(tmp, ignore);
        throw;
    }
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    if (ec) {
        const std::string why = ec.message();  // before the clean-up, which resets ec
        std::error_code ignore;
        std::filesystem::remove(tmp, ignore);
        throw error(path.string() + ": cannot rename the finished file into place: " + why);
    }
}

// Checks, before any work, that `path` can be written as write_via_temporary writes it: its
// directory exists and a file can be created there (the temporary's name, created with O_EXCL
// and removed at once). Access bits say nothing to root, and /proc or a read-only mount refuse
// only the create itself. Throws "LABEL: ..." with the cause.
inline void check_can_create(const std::filesystem::path& path, const std::string& label) {
    const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
    std::error_code ec;
    if (!std::filesystem::is_directory(dir, ec)) throw error(label + ": the directory " + dir.string() + " does not exist");
    const auto tmp = temporary_for(path);
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (fd < 0) {
        if (errno == EEXIST) return;  // a temporary of an earlier run: the write replaces it
        throw error(label + ": cannot create a file in " + dir.string() + ": " + std::strerror(errno));
    }
    ::close(fd);
    ::unlink(tmp.c_str());
}

// Writes `parts` one after the other to `path` with checked POSIX writes (short writes
// continued, EINTR retried) and a checked close, so that a full disk is an error here and never
// a short file that looks complete. `flags` are added to O_WRONLY | O_CREAT | O_CLOEXEC (O_TRUNC
// or O_APPEND). Throws tvvr::error naming `shown` (the file's final name) and the problem.
inline void write_parts_checked(const std::filesystem::path& path, std::initializer_list<std::span<const std::byte>> parts,
                                const std::filesystem::path& shown, int flags = O_TRUNC) {
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC | flags, 0644);
    if (fd < 0) throw error(shown.string() + ": cannot create: " + std::strerror(errno));
    for (const auto bytes : parts) {
        std::size_t done = 0;
        while (done < bytes.size()) {
            // 16 MiB a call, a stop looked at between them (tvvr convert and synth: SIGINT during
            // a large step's write unwinds within a fraction of a second; the caller's temporary goes).
            if (stop_signal.load(std::memory_order_relaxed) != 0) {
                ::close(fd);
                throw_if_stop_requested();
            }
            constexpr std::size_t chunk = std::size_t{16} << 20;
            const ssize_t n = ::write(fd, bytes.data() + done, std::min(chunk, bytes.size() - done));
            if (n < 0 && errno == EINTR) continue;
            if (n <= 0) {
                const int e = n < 0 ? errno : ENOSPC;
                ::close(fd);
                throw error(shown.string() + ": cannot write: " + std::strerror(e));
            }
            done += static_cast<std::size_t>(n);
        }
    }
    if (::close(fd) != 0) throw error(shown.string() + ": cannot write: " + std::strerror(errno));
}

inline void write_bytes_checked(const std::filesystem::path& path, std::span<const std::byte> bytes,
                                const std::filesystem::path& shown, int flags = O_TRUNC) {
    write_parts_checked(path, {bytes}, shown, flags);
}

// The whole of `text` as the new content of `path`, or on failure `path` as it was.
inline void replace_file(const std::filesystem::path& path, std::string_view text) {
    write_via_temporary(path, [&](const std::filesystem::path& tmp) {
        write_bytes_checked(tmp, std::as_bytes(std::span(text.data(), text.size())), path);
    });
}

}  // namespace tvvr
