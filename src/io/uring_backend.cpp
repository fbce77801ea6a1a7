// The io_uring backend: one ring; completions are noticed through an eventfd registered with
// the ring and watched by the host's event loop, so the host thread never blocks on the ring.
#include <liburing.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <string>

#include <asio/io_context.hpp>
#include <asio/posix/stream_descriptor.hpp>

#include "common/error.hpp"
#include "io/backend.hpp"

namespace tvvr::io {
namespace {

class uring_backend final : public backend {
public:
    uring_backend(asio::io_context& host, io_uring& ring, int efd, completion_fn done)
        : ring_(ring), watch_(host, efd), done_(std::move(done)) {}

    ~uring_backend() override {
        alive_.reset();
        // Buffers handed to the kernel stay alive until their completion arrives: reap them all.
        while (in_flight_ > 0) {
            io_uring_cqe* cqe = nullptr;
            if (io_uring_wait_cqe(&ring_, &cqe) < 0) break;
            io_uring_cqe_seen(&ring_, cqe);
            --in_flight_;
        }
        io_uring_unregister_eventfd(&ring_);
        io_uring_queue_exit(&ring_);
        delete &ring_;
        // watch_ closes the eventfd
    }

    void submit(const read_op& op) override {
        io_uring_sqe* sqe = io_uring_get_sqe(&ring_);
        if (!sqe) {  // the submission queue is full: hand what is there to the kernel first
            io_uring_submit(&ring_);
            sqe = io_uring_get_sqe(&ring_);
            if (!sqe) throw error("io_uring: no submission queue entry free");
        }
        if (op.buf_index >= 0) io_uring_prep_read_fixed(sqe, op.fd, op.buf, op.len, op.offset, op.buf_index);
        else io_uring_prep_read(sqe, op.fd, op.buf, op.len, op.offset);
        io_uring_sqe_set_data64(sqe, op.tag);
        ++in_flight_;
    }

    void flush() override {
        // Every prepared entry must reach the kernel now: an entry left in the submission queue
        // is counted in flight, and with nothing more to submit its completion would never come
        // (the run waiting for ever). EAGAIN (the kernel short of memory) and EINTR pass; so does
        // EBUSY, which needs completions reaped and cannot happen here (at most `depth` reads in
        // flight, a completion queue twice that). A ring that keeps refusing is an error.
        for (int tries = 0; io_uring_sq_ready(&ring_) > 0; ++tries) {
            const int rc = io_uring_submit(&ring_);
            if (rc > 0) continue;
            if ((rc < 0 && rc != -EAGAIN && rc != -EINTR && rc != -EBUSY) || tries >= 1000)
                throw error(std::string("io_uring_submit: ") + (rc < 0 ? std::strerror(-rc) : "the kernel took nothing"));
            const timespec pause{0, 1000000};  // 1 ms
            ::nanosleep(&pause, nullptr);
        }
        arm();
    }

    bool register_buffers(std::span<const iovec> bufs) override {
        return io_uring_register_buffers(&ring_, bufs.data(), static_cast<unsigned>(bufs.size())) == 0;
    }

    backend_kind kind() const override { return backend_kind::uring; }

private:
    // One wait on the eventfd at a time, and only while something is in flight, so an idle
    // host context has no pending work from us.
    void arm() {
        if (armed_ || in_flight_ == 0) return;
        std::weak_ptr<int> alive = alive_;
        watch_.async_wait(asio::posix::descriptor_base::wait_read, [this, alive](std::error_code ec) {
            if (alive.expired()) return;  // the backend is gone; `this` must not be touched
            armed_ = false;
            if (!ec) reap();
        });
        // Only once the wait exists: set before, a wait that could not be made (out of memory)
        // left the flag on and no one watching, and every later read waited for ever.
        armed_ = true;
    }

    void reap() {
        // Read the counter before draining: a completion posted after the drain signals again.
        std::uint64_t count = 0;
        [[maybe_unused]] auto n = ::read(watch_.native_handle(), &count, sizeof count);
        io_uring_cqe* cqe = nullptr;
        while (io_uring_peek_cqe(&ring_, &cqe) == 0 && cqe) {
            const std::uint64_t tag = io_uring_cqe_get_data64(cqe);
            const int res = cqe->res;
            io_uring_cqe_seen(&ring_, cqe);
            --in_flight_;
            done_(tag, res);  // may submit and flush again
        }
        arm();
    }

    io_uring& ring_;
    asio::posix::stream_descriptor watch_;
    completion_fn done_;
    unsigned in_flight_ = 0;
    bool armed_ = false;
    std::shared_ptr<int> alive_ = std::make_shared<int>(0);
};

}  // namespace

uring_result make_uring_backend(asio::io_context& host, unsigned depth, completion_fn done, int fake_setup_errno) {
    uring_result r;
    if (fake_setup_errno != 0) {
        r.setup_errno = fake_setup_errno;
        return r;
    }
    auto* ring = new io_uring{};
    const int rc = io_uring_queue_init(depth, ring, 0);
    if (rc < 0) {
        delete ring;
        r.setup_errno = -rc;
        return r;
    }
    const int efd = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
    if (efd < 0 || io_uring_register_eventfd(ring, efd) < 0) {
        const int e = errno;
        if (efd >= 0) ::close(efd);
        io_uring_queue_exit(ring);
        delete ring;
        throw error(std::string("io_uring: cannot register an eventfd: ") + std::strerror(e));
    }
    r.ok = std::make_unique<uring_backend>(host, *ring, efd, std::move(done));
    return r;
}

}  // namespace tvvr::io
