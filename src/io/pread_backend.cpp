// The pread backend: its own thread does blocking preads and posts each result back to the host.
#include <unistd.h>

#include <cerrno>
#include <thread>

#include <asio/executor_work_guard.hpp>
#include <asio/io_context.hpp>
#include <asio/post.hpp>

#include "common/out_of_memory.hpp"
#include "io/backend.hpp"

namespace tvvr::io {
namespace {

// The worker is an io_context of its own, run by one thread: ops queue in it in submission
// order, and the queue's synchronisation is Asio's (no mutex of ours).
class pread_backend final : public backend {
public:
    pread_backend(asio::io_context& host, completion_fn done)
        : host_(host), done_(std::move(done)), guard_(worker_.get_executor()), thread_([this] { worker_.run(); }) {}

    ~pread_backend() override {
        alive_.reset();  // results still posted to the host are dropped
        guard_.reset();
        thread_.join();  // every queued pread has run: no buffer is written after this
    }

    void submit(const read_op& op) override {
        std::weak_ptr<int> alive = alive_;
        asio::post(worker_, [this, op, alive] {
            ssize_t n = ::pread(op.fd, op.buf, op.len, static_cast<off_t>(op.offset));
            const int res = n < 0 ? -errno : static_cast<int>(n);
            // host_ outlives the backend (the manager is destroyed before its context). A result
            // that cannot be posted (out of memory) is a read the host waits for for ever: the
            // run ends through the last net instead.
            try {
                asio::post(host_, [this, alive, tag = op.tag, res] {
                    if (alive.expired()) return;
                    done_(tag, res);
                });
            } catch (const std::bad_alloc&) {
                die_of_memory(TVVR_OOM_MESSAGE("while handing a read's result to the host"));
            }
        });
    }

    void flush() override {}
    backend_kind kind() const override { return backend_kind::pread; }

private:
    asio::io_context& host_;
    completion_fn done_;
    asio::io_context worker_{1};
    asio::executor_work_guard<asio::io_context::executor_type> guard_;
    std::shared_ptr<int> alive_ = std::make_shared<int>(0);
    std::thread thread_;
};

}  // namespace

std::unique_ptr<backend> make_pread_backend(asio::io_context& host, completion_fn done) {
    return std::make_unique<pread_backend>(host, std::move(done));
}

}  // namespace tvvr::io
