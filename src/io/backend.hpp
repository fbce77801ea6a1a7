// The interface between the I/O manager and one way of reading files (io_uring or a pread thread).
#pragma once

#include <sys/uio.h>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string_view>

#include "common/names.hpp"

namespace asio { class io_context; }

namespace tvvr::io {

enum class backend_kind { automatic, uring, pread };
inline constexpr enum_name<backend_kind> backend_kind_names[] = {
    {backend_kind::automatic, "auto"}, {backend_kind::uring, "uring"}, {backend_kind::pread, "pread"}};
inline const char* backend_name(backend_kind k) { return name_in(backend_kind_names, k).data(); }

// One read of `len` bytes at `offset` of `fd` into `buf`. buf_index >= 0 names a buffer
// registered with register_buffers (buf lies inside it).
struct read_op {
    int fd = -1;
    std::uint64_t offset = 0;
    std::byte* buf = nullptr;
    std::uint32_t len = 0;
    int buf_index = -1;
    std::uint64_t tag = 0;
};

// Called on the host thread with the op's tag and its result: bytes read, or -errno.
using completion_fn = std::function<void(std::uint64_t tag, int result)>;

class backend {
public:
    virtual ~backend() = default;
    // Host thread. `op.buf` must stay valid until its completion has been delivered; the
    // destructor waits for every op in flight, so no buffer is written after it returns.
    virtual void submit(const read_op& op) = 0;
    // Host thread: hands the ops submitted so far to the kernel (io_uring) or the worker.
    virtual void flush() = 0;
    // Registers buffers for fixed-buffer reads; false when the backend cannot.
    virtual bool register_buffers(std::span<const iovec>) { return false; }
    virtual backend_kind kind() const = 0;
};

// Ring setup failed with -result (EPERM, ENOSYS, EINVAL... ) or the backend is ready.
struct uring_result {
    std::unique_ptr<backend> ok;
    int setup_errno = 0;
};
// `fake_setup_errno` != 0 makes ring setup fail with that errno (tests).
uring_result make_uring_backend(asio::io_context& host, unsigned depth, completion_fn done, int fake_setup_errno);
std::unique_ptr<backend> make_pread_backend(asio::io_context& host, completion_fn done);

}  // namespace tvvr::io
