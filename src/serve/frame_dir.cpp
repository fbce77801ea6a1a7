// Reading frame files from a run's directory without following links (see frame_dir.hpp).
#include "serve/frame_dir.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <utility>

#include "common/error.hpp"
#include "common/one_line.hpp"

namespace tvvr::serve {

namespace {
struct closer {
    int fd;
    ~closer() {
        if (fd >= 0) ::close(fd);
    }
};

std::string mib(std::size_t bytes) {
    return bytes % (std::size_t{1} << 20) == 0 ? std::to_string(bytes >> 20) + " MiB" : std::to_string(bytes) + " bytes";
}
}  // namespace

frame_dir::frame_dir(std::filesystem::path dir, std::size_t limit) : path_(std::move(dir)), limit_(limit) {}

frame_dir::frame_dir(frame_dir&& other) noexcept
    : path_(std::move(other.path_)), limit_(other.limit_), dir_fd_(std::exchange(other.dir_fd_, -1)) {}

frame_dir& frame_dir::operator=(frame_dir&& other) noexcept {
    if (this != &other) {
        if (dir_fd_ >= 0) ::close(dir_fd_);
        path_ = std::move(other.path_);
        limit_ = other.limit_;
        dir_fd_ = std::exchange(other.dir_fd_, -1);
    }
    return *this;
}

frame_dir::~frame_dir() {
    if (dir_fd_ >= 0) ::close(dir_fd_);
}

int frame_dir::open_checked(const std::string& name) {
    if (path_.empty() || name.empty() || name.find('/') != std::string::npos) return -1;
    const std::string shown = one_line((path_ / name).string());
    if (dir_fd_ < 0) {
        // The run may not have made its directory yet: nothing to read until it has.
        dir_fd_ = ::open(path_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
        if (dir_fd_ < 0) return -1;
    }
    const int fd = ::openat(dir_fd_, name.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
    if (fd < 0) {
        if (errno == ENOENT) return -1;
        if (errno == ELOOP) throw tvvr::error(shown + ": is a symbolic link; the live view serves only regular files of the run's directory");
        throw tvvr::error(shown + ": cannot open the frame: " + std::strerror(errno));
    }
    closer guard{fd};
    struct stat st {};
    if (::fstat(fd, &st) != 0) throw tvvr::error(shown + ": cannot read the frame: " + std::strerror(errno));
    if (!S_ISREG(st.st_mode))
        throw tvvr::error(shown + ": is not a regular file (a directory, FIFO, socket or device); the live view serves only regular files");
    if (static_cast<std::uint64_t>(st.st_size) > limit_)
        throw tvvr::error(shown + ": " + std::to_string(st.st_size) + " bytes, more than the " + mib(limit_) +
                          " the live view reads of a frame");
    guard.fd = -1;
    return fd;
}

std::optional<std::string> frame_dir::read_prefix(const std::string& name, std::size_t bytes) {
    const int fd = open_checked(name);
    if (fd < 0) return std::nullopt;
    closer guard{fd};
    const std::string shown = one_line((path_ / name).string());
    // At most limit + 1 bytes, whatever fstat said: a file that grows while read is caught by the
    // one byte more, and never read past it.
    const std::size_t want = std::min(bytes, limit_ + 1);
    struct stat st {};
    ::fstat(fd, &st);
    std::string out(std::min<std::size_t>(want, static_cast<std::size_t>(st.st_size) + 1), '\0');
    std::size_t done = 0;
    for (;;) {
        if (done == out.size()) {
            if (out.size() >= want) break;
            out.resize(std::min(want, out.size() + 65536));
        }
        const ssize_t n = ::read(fd, out.data() + done, out.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) throw tvvr::error(shown + ": cannot read the frame: " + std::strerror(errno));
        if (n == 0) break;
        done += static_cast<std::size_t>(n);
    }
    out.resize(done);
    if (done > limit_)
        throw tvvr::error(shown + ": grew past the " + mib(limit_) + " the live view reads of a frame while it was read");
    return out;
}

std::optional<std::string> frame_dir::read(const std::string& name) { return read_prefix(name, limit_ + 1); }

bool frame_dir::with_path(const std::string& name, const std::function<void(const std::filesystem::path&)>& use) {
    const int fd = open_checked(name);
    if (fd < 0) return false;
    closer guard{fd};
    use("/proc/self/fd/" + std::to_string(fd));
    return true;
}

}  // namespace tvvr::serve
