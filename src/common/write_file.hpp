// Writing a file so that it appears only complete: checked POSIX writes to a temporary name in
// the same directory, then rename; on any failure the temporary is removed. Every tvvr output
// (frames, CSVs, NRRD steps, bricked stores, manifests) is written through here.
#pragma once

#include <fcntl.h>
#include <unistd.h>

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
            const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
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
