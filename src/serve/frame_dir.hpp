// A run's directory as the live view reads frames from it: only regular files in that directory,
// opened by name in it without following a symbolic link, and never more than a bound in bytes.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>

namespace tvvr::serve {

// What the live view reads of one frame file at most: 128 MiB. The frames of a run are far
// smaller (a 4096 x 4096 PNG of noise is 48 MiB); a file larger than this is not read at all, so
// one huge or sparse file costs no memory and only its own request fails.
inline constexpr std::size_t default_frame_file_limit = std::size_t{128} << 20;

// Used only by the server's thread (or, before the server starts, by the thread that makes it).
class frame_dir {
public:
    frame_dir() = default;  // no directory (--no-output): every read finds nothing
    // `dir` is opened (O_DIRECTORY, following the path as the user gave it) on the first read and
    // kept, so a frame is looked up in that directory even if the name is later made a link.
    frame_dir(std::filesystem::path dir, std::size_t limit);
    frame_dir(frame_dir&& other) noexcept;
    frame_dir& operator=(frame_dir&& other) noexcept;
    frame_dir(const frame_dir&) = delete;
    frame_dir& operator=(const frame_dir&) = delete;
    ~frame_dir();

    bool empty() const { return path_.empty(); }
    const std::filesystem::path& path() const { return path_; }
    std::size_t limit() const { return limit_; }

    // The whole of `name` (a file name, no '/'), at most `limit` bytes: nothing when the directory
    // or the file does not exist. The file is opened with O_NOFOLLOW and O_NONBLOCK and checked
    // with fstat on the open descriptor, so what was checked is what is read. Throws tvvr::error
    // naming the file when it is a symbolic link, not a regular file (FIFO, device, directory),
    // larger than the limit (also when it grows while read) or unreadable.
    std::optional<std::string> read(const std::string& name);
    // The first `bytes` bytes of `name` (fewer when it is shorter), opened and checked as read().
    std::optional<std::string> read_prefix(const std::string& name, std::size_t bytes);
    // For decoders that take a path (OpenEXR): opens and checks `name` as read() does, then calls
    // `use` with /proc/self/fd/N, a path to that very open file (a link put there meanwhile is
    // not followed). False when the file does not exist. The path is valid only during `use`.
    bool with_path(const std::string& name, const std::function<void(const std::filesystem::path&)>& use);

private:
    int open_checked(const std::string& name);  // -1: no such file; throws as read() does
    std::filesystem::path path_;
    std::size_t limit_ = default_frame_file_limit;
    int dir_fd_ = -1;
};

}  // namespace tvvr::serve
