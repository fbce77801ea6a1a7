// Writing a file so that it appears only complete: checked POSIX writes to a temporary of a
// unique name in the same directory, created exclusively (never through a link), then rename; on
// any failure the temporary is removed. Every tvvr output
// (frames, CSVs, NRRD steps, bricked stores, manifests) is written through here.
#pragma once

#include <fcntl.h>
#include <sys/random.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <functional>
#include <initializer_list>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>

#include "common/error.hpp"
#include "common/out_of_memory.hpp"
#include "common/stop_signal.hpp"

namespace tvvr {

// The temporaries of `path`: ".NAME.XXXXXX.tmp" in the same directory, XXXXXX six random
// letters and digits, so that no name is known before the file exists and nothing planted under
// a name can be written through. A name of this pattern (and ".NAME.tmp", the fixed name older
// tvvr versions used) is a leftover of a write that never finished.
inline std::filesystem::path unique_temporary_for(const std::filesystem::path& path) {
    static constexpr char letters[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789";
    unsigned char random[6] = {};
    if (::getrandom(random, sizeof random, GRND_NONBLOCK) != static_cast<ssize_t>(sizeof random)) {
        // No entropy yet (early boot): a per-process counter mixed with the pid and the clock;
        // O_EXCL below still refuses any name that is taken. Relaxed: only that no two calls
        // get the same count matters, which every memory order gives.
        static std::atomic<std::uint64_t> counter{0};
        std::uint64_t x = (static_cast<std::uint64_t>(::getpid()) << 32) ^ counter.fetch_add(1, std::memory_order_relaxed) ^
                          static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
        for (auto& c : random) c = static_cast<unsigned char>((x = x * 6364136223846793005ull + 1442695040888963407ull) >> 56);
    }
    std::string suffix(6, 'X');
    for (std::size_t i = 0; i < suffix.size(); ++i) suffix[i] = letters[random[i] % (sizeof letters - 1)];
    return path.parent_path() / ("." + path.filename().string() + "." + suffix + ".tmp");
}

// Whether `name` (a directory entry) is a temporary of the file named `final_name` beside it.
inline bool is_temporary_of(std::string_view name, std::string_view final_name) {
    const std::size_t head = 1 + final_name.size();
    if (name.size() < head || name[0] != '.' || name.substr(1, final_name.size()) != final_name) return false;
    const std::string_view rest = name.substr(head);
    if (rest == ".tmp") return true;
    if (rest.size() != 1 + 6 + 4 || rest[0] != '.' || rest.substr(7) != ".tmp") return false;
    for (const char c : rest.substr(1, 6))
        if (!((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9'))) return false;
    return true;
}

// A file being written under a unique temporary name beside `path` (unique_temporary_for),
// created with O_CREAT | O_EXCL | O_NOFOLLOW: never a file or a link that was there before, so
// a planted link is neither followed nor renamed into the final name. commit() closes it
// (checked) and renames it to `path`; without a commit the destructor removes it. While it
// lives, the last net for memory (common/out_of_memory.hpp) removes it too, if the process has
// to end meanwhile. Neither copied nor moved: the last net holds the name's address.
class temporary_file {
public:
    explicit temporary_file(std::filesystem::path path) : path_(std::move(path)) {
        const temporary_being_written creating;  // the last net waits for a create in progress
        for (int attempt = 0;; ++attempt) {
            in_flight_.reset();
            tmp_ = unique_temporary_for(path_);
            in_flight_.emplace(tmp_);
            fd_ = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
            if (fd_ >= 0) return;
            if (errno != EEXIST || attempt == 16) {
                const int e = errno;
                in_flight_.reset();
                throw error(path_.string() + ": cannot create: " + std::strerror(e));
            }
        }
    }
    ~temporary_file() {
        if (fd_ >= 0) ::close(fd_);
        if (!committed_) ::unlink(tmp_.c_str());
    }
    temporary_file(const temporary_file&) = delete;
    temporary_file& operator=(const temporary_file&) = delete;

    int fd() const noexcept { return fd_; }
    const std::filesystem::path& name() const noexcept { return tmp_; }
    const std::filesystem::path& final_path() const noexcept { return path_; }

    // Closes the file (a failed close, the last chance for a full disk to show, is an error)
    // and renames it to the final name (atomic within a directory; a link there is replaced,
    // not followed). Throws tvvr::error naming the final name; the temporary then goes.
    void commit() {
        const int fd = std::exchange(fd_, -1);
        if (::close(fd) != 0) throw error(path_.string() + ": cannot write: " + std::strerror(errno));
        if (::rename(tmp_.c_str(), path_.c_str()) != 0)
            throw error(path_.string() + ": cannot rename the finished file into place: " + std::strerror(errno));
        committed_ = true;
    }

private:
    std::filesystem::path path_, tmp_;
    std::optional<temporary_in_flight> in_flight_;
    int fd_ = -1;
    bool committed_ = false;
};

// Writes `parts` one after the other to the open descriptor `fd` with checked POSIX writes
// (short writes continued, EINTR retried), so that a full disk is an error here and never a
// short file that looks complete. Throws tvvr::error naming `shown` (the file's final name).
inline void write_parts_to(int fd, std::initializer_list<std::span<const std::byte>> parts, const std::filesystem::path& shown) {
    for (const auto bytes : parts) {
        std::size_t done = 0;
        while (done < bytes.size()) {
            // 16 MiB a call, a stop looked at between them (tvvr convert and synth: SIGINT during
            // a large step's write unwinds within a fraction of a second; the caller's temporary goes).
            throw_if_stop_requested();
            constexpr std::size_t chunk = std::size_t{16} << 20;
            const ssize_t n = ::write(fd, bytes.data() + done, std::min(chunk, bytes.size() - done));
            if (n < 0 && errno == EINTR) continue;
            if (n <= 0) throw error(shown.string() + ": cannot write: " + std::strerror(n < 0 ? errno : ENOSPC));
            done += static_cast<std::size_t>(n);
        }
    }
}

// Calls write(fd) on a new temporary_file for `path`, then commits it: the file appears under
// `path` only complete. On failure the temporary is removed and the error rethrown.
inline void write_via_temporary(const std::filesystem::path& path, const std::function<void(int fd)>& write) {
    temporary_file tmp(path);
    {
        const temporary_being_written writing;
        write(tmp.fd());
    }
    tmp.commit();
}

// `parts`, one after the other, as the whole new content of `path` (write_via_temporary).
inline void write_whole_file(const std::filesystem::path& path, std::initializer_list<std::span<const std::byte>> parts) {
    write_via_temporary(path, [&](int fd) { write_parts_to(fd, parts, path); });
}

// Checks, before any work, that `path` can be written as write_via_temporary writes it: its
// directory exists and a file can be created there (under a unique temporary name, created
// O_EXCL | O_NOFOLLOW and removed at once). Access bits say nothing to root, and /proc or a
// read-only mount refuse only the create itself.
// Throws "LABEL: ..." with the cause.
inline void check_can_create(const std::filesystem::path& path, const std::string& label) {
    const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
    std::error_code ec;
    if (!std::filesystem::is_directory(dir, ec)) throw error(label + ": the directory " + dir.string() + " does not exist");
    const auto tmp = unique_temporary_for(path);
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
    if (fd < 0) throw error(label + ": cannot create a file in " + dir.string() + ": " + std::strerror(errno));
    ::close(fd);
    ::unlink(tmp.c_str());
}

// Writes `parts` to `path` itself (write_parts_to) with a checked close: for an append to a file
// that is there (a --summary CSV), and for files inside a directory this run just made (tvvr
// convert's store); everything else goes through write_via_temporary. `flags` are added to
// O_WRONLY | O_CREAT | O_CLOEXEC (O_TRUNC or O_APPEND). Throws tvvr::error naming `shown`.
inline void write_parts_checked(const std::filesystem::path& path, std::initializer_list<std::span<const std::byte>> parts,
                                const std::filesystem::path& shown, int flags = O_TRUNC) {
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC | flags, 0644);
    if (fd < 0) throw error(shown.string() + ": cannot create: " + std::strerror(errno));
    try {
        write_parts_to(fd, parts, shown);
    } catch (...) {
        ::close(fd);
        throw;
    }
    if (::close(fd) != 0) throw error(shown.string() + ": cannot write: " + std::strerror(errno));
}

inline void write_bytes_checked(const std::filesystem::path& path, std::span<const std::byte> bytes,
                                const std::filesystem::path& shown, int flags = O_TRUNC) {
    write_parts_checked(path, {bytes}, shown, flags);
}

// The whole of `text` as the new content of `path`, or on failure `path` as it was.
inline void replace_file(const std::filesystem::path& path, std::string_view text) {
    write_whole_file(path, {std::as_bytes(std::span(text.data(), text.size()))});
}

}  // namespace tvvr
