// Chunking, queue depth, retries, direct I/O and the bandwidth limit, shared by both backends.
#include "io/io_manager.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cassert>
#include <cerrno>
#include <cstdio>
#include <cstring>

#include <asio/redirect_error.hpp>
#include <asio/use_awaitable.hpp>

#include "common/error.hpp"
#include "common/out_of_memory.hpp"
#include "runtime/event.hpp"

namespace tvvr::io {

// A chunk is one piece's bytes [want_off, want_off + want_len) read into `dst`. Buffered, it is
// read in place; direct, the aligned range around it is read into a bounce buffer and copied.
struct io_manager::chunk {
    request* req = nullptr;
    int piece = 0;
    int fd = -1;
    bool direct = false;
    std::uint64_t want_off = 0;
    std::byte* dst = nullptr;
    std::size_t want_len = 0;
    std::uint64_t read_off = 0;  // where the first read starts
    std::size_t read_len = 0;    // bytes asked of the first read
    std::size_t needed = 0;      // bytes from read_off that must arrive
    std::size_t got = 0;
    int bounce = -1;
    bool charged = false;        // taken from the token bucket
    chunk* next = nullptr;       // in pending_
};

void io_manager::chunk_queue::push_back(chunk& c) noexcept {
    c.next = nullptr;
    if (tail) tail->next = &c;
    else head = &c;
    tail = &c;
}

void io_manager::chunk_queue::push_front(chunk& c) noexcept {
    c.next = head;
    head = &c;
    if (!tail) tail = &c;
}

void io_manager::chunk_queue::pop_front() noexcept {
    head = head->next;
    if (!head) tail = nullptr;
}

struct io_manager::request {
    explicit request(asio::io_context& ctx) : done_event(ctx.get_executor()) {}
    ~request() {
        for (int fd : fds)
            if (fd >= 0) ::close(fd);
    }
    std::vector<read_piece> pieces;
    std::vector<int> fds;
    std::vector<chunk> chunks;
    std::size_t open = 0;
    std::exception_ptr failure;
    bool done = false;
    runtime::event done_event;
};

io_manager::io_manager(asio::io_context& host, io_options opts, int fake_ring_errno)
    : host_(host), opts_(opts), throttle_(host) {
    assert(opts_.chunk_bytes <= (std::size_t{1} << 30) && opts_.queue_depth >= 1 && opts_.queue_depth <= 4096);
    opts_.chunk_bytes = std::max<std::size_t>(
        direct_alignment, (opts_.chunk_bytes + direct_alignment - 1) / direct_alignment * direct_alignment);
    std::weak_ptr<int> alive = alive_;
    completion_fn done = [this, alive](std::uint64_t tag, int res) {
        if (!alive.expired()) on_complete(tag, res);
    };
    if (opts_.backend != backend_kind::pread) {
        auto r = make_uring_backend(host, opts_.queue_depth, done, fake_ring_errno);
        if (r.ok) {
            backend_ = std::move(r.ok);
        } else {
            const int e = r.setup_errno;
            const std::string why = std::string("io_uring ring setup failed: ") + std::strerror(e);
            if (opts_.backend == backend_kind::uring || (e != EPERM && e != ENOSYS && e != EINVAL))
                throw error(why + (opts_.backend == backend_kind::uring ? " (asked for --io uring)" : ""));
            std::fprintf(stderr, "tvvr: %s; reading with the pread thread instead\n", why.c_str());
        }
    }
    if (!backend_) backend_ = make_pread_backend(host, done);
    if (opts_.direct) {
        std::vector<iovec> iov;
        for (unsigned i = 0; i < opts_.queue_depth; ++i) {
            bounce_.emplace_back(opts_.chunk_bytes);
            free_bounce_.push_back(static_cast<int>(i));
            iov.push_back({bounce_.back().data(), bounce_.back().capacity()});
        }
        registered_ = backend_->register_buffers(iov);
    }
    if (opts_.bandwidth_mbps > 0)
        bucket_.emplace(opts_.bandwidth_mbps * 1e6, static_cast<double>(opts_.chunk_bytes), now_s());
}

io_manager::~io_manager() {
    alive_.reset();
    backend_.reset();  // waits for every read in flight
}

backend_kind io_manager::backend() const { return backend_->kind(); }

double io_manager::now_s() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

std::chrono::duration<double> io_manager::busy_time() const {
    auto b = busy_;
    if (in_flight_ > 0) b += std::chrono::steady_clock::now() - busy_since_;
    return b;
}

int io_manager::open_file(const std::filesystem::path& path, bool& direct) {
    int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | (direct ? O_DIRECT : 0));
    if (fd < 0 && direct && errno == EINVAL) {
        if (!said_direct_refused_) {
            std::fprintf(stderr, "tvvr: the file system of %s refuses O_DIRECT; reading buffered\n", path.c_str());
            said_direct_refused_ = true;
        }
        direct = false;
        fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    }
    if (fd < 0) throw error(path.string() + ": cannot open (" + std::strerror(errno) + ")");
    return fd;
}

asio::awaitable<void> io_manager::read(const std::filesystem::path& path, std::uint64_t offset,
                                       std::span<std::byte> dst) {
    std::vector<read_piece> one(1);  // (a braced list here trips a GCC 12 coroutine bug)
    one[0].path = path;
    one[0].offset = offset;
    one[0].dst = dst;
    co_await read_many(std::move(one));
}

asio::awaitable<void> io_manager::read_many(std::vector<read_piece> pieces) {
    // The request lives in this frame until every one of its chunks has completed or been
    // dropped, so no completion can reach a destroyed request.
    request req(host_);
    req.pieces = std::move(pieces);
    std::size_t n_chunks = 0;
    const std::uint64_t c = opts_.chunk_bytes;
    for (const auto& p : req.pieces)
        if (!p.dst.empty()) n_chunks += static_cast<std::size_t>((p.offset + p.dst.size() - 1) / c - p.offset / c + 1);
    req.chunks.reserve(n_chunks);  // chunks are never moved once queued
    for (std::size_t i = 0; i < req.pieces.size(); ++i) {
        const auto& p = req.pieces[i];
        if (p.dst.empty()) {
            req.fds.push_back(-1);
            continue;
        }
        bool direct = opts_.direct;
        req.fds.push_back(open_file(p.path, direct));
        const std::uint64_t end = p.offset + p.dst.size();
        for (std::uint64_t a = p.offset; a < end;) {
            const std::uint64_t b = std::min(end, (a / c + 1) * c);  // chunks end at multiples of c
            chunk ch;
            ch.req = &req;
            ch.piece = static_cast<int>(i);
            ch.fd = req.fds.back();
            ch.direct = direct;
            ch.want_off = a;
            ch.dst = p.dst.data() + (a - p.offset);
            ch.want_len = static_cast<std::size_t>(b - a);
            if (direct) {
                ch.read_off = a / direct_alignment * direct_alignment;
                ch.read_len = static_cast<std::size_t>((b + direct_alignment - 1) / direct_alignment * direct_alignment -
                                                       ch.read_off);
                ch.needed = static_cast<std::size_t>(b - ch.read_off);
            } else {
                ch.read_off = a;
                ch.read_len = ch.needed = ch.want_len;
            }
            req.chunks.push_back(ch);
            a = b;
        }
    }
    req.open = req.chunks.size();
    if (req.open == 0) co_return;
    // From here the request's chunks are the kernel's (or queued): this frame must not end before
    // every one of them has completed, or a completion would write into a request, and a read into
    // a buffer, that are gone. Queueing allocates nothing; what can still fail is a small
    // allocation inside Asio (the wait on the ring, the bandwidth timer, the pread thread's post,
    // this coroutine's own wait), and that one cannot be reported without abandoning the reads in
    // flight: the run ends through the last net, as one line (common/out_of_memory.hpp). Before
    // session 11 such a failure left the request's chunks queued or in flight with the frame gone,
    // or the ring's completions unwatched and the run waiting for ever (tests/io's allocation
    // sweep).
    for (auto& ch : req.chunks) pending_.push_back(ch);
    try {
        pump();
        while (!req.done) co_await req.done_event.wait();
    } catch (const std::bad_alloc&) {
        die_of_memory(TVVR_OOM_MESSAGE("while a read was in flight"));
    } catch (const std::exception& e) {
        // The ring refused a submission (io_uring_submit failing again and again): the same
        // holds, so the run ends with that error as its one line.
        char line[512];
        std::snprintf(line, sizeof line, "%s (with reads in flight)", e.what());
        die_of_memory(line);
    }
    if (req.failure) std::rethrow_exception(req.failure);
}

void io_manager::cancel() {
    // The error every queued chunk fails with is made first: out of memory here, cancel() throws
    // with the manager as it was, instead of stopping half way through the queue with chunks that
    // nothing will fail or submit (and their request waiting for ever).
    if (!cancel_error_) cancel_error_ = std::make_exception_ptr(error("read cancelled: the run is stopping"));
    cancelled_ = true;
    throttle_.cancel();
    pump();
}

void io_manager::pump() {
    if (cancelled_) {
        while (!pending_.empty()) {
            chunk& c = pending_.front();
            pending_.pop_front();
            fail(c, cancel_error_);
        }
        return;
    }
    const bool was_idle = in_flight_ == 0;
    bool submitted = false;
    while (in_flight_ < opts_.queue_depth && !pending_.empty()) {
        chunk& c = pending_.front();
        if (c.req->failure) {  // the request has failed: its chunks not yet in flight are dropped
            pending_.pop_front();
            finish(c);
            continue;
        }
        if (bucket_ && !c.charged) {
            const double wait = bucket_->delay(now_s());
            if (wait > 0) {
                if (!throttle_armed_) {
                    // At most an hour a wait (then the bucket is asked again): a tiny bandwidth's
                    // debt in seconds would overflow the clock's nanoseconds.
                    throttle_.expires_after(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                        std::chrono::duration<double>(std::min(wait, 3600.0))));
                    std::weak_ptr<int> alive = alive_;
                    throttle_.async_wait([this, alive](std::error_code) {
                        if (alive.expired()) return;
                        throttle_armed_ = false;
                        pump();
                    });
                    throttle_armed_ = true;  // only once the wait exists: a failed one is tried again
                }
                break;
            }
            bucket_->take(c.want_len, now_s());
            c.charged = true;
        }
        if (c.direct && c.bounce < 0) {
            c.bounce = free_bounce_.back();
            free_bounce_.pop_back();
        }
        read_op op;
        op.fd = c.fd;
        op.offset = c.read_off + c.got;
        op.len = static_cast<std::uint32_t>(c.read_len - c.got);
        op.tag = reinterpret_cast<std::uint64_t>(&c);
        if (c.direct) {
            op.buf = bounce_[static_cast<std::size_t>(c.bounce)].data() + c.got;
            if (registered_) op.buf_index = c.bounce;
        } else {
            op.buf = c.dst + c.got;
        }
        try {
            backend_->submit(op);
        } catch (const error& e) {
            // Not handed to the kernel (no submission entry free): the chunk fails its request
            // here, never leaving it waiting for a read that does not exist.
            pending_.pop_front();
            fail(c, e.what());
            continue;
        }
        pending_.pop_front();  // once submitted: a submission that throws leaves it queued
        ++in_flight_;
        submitted = true;
    }
    if (submitted) {
        if (was_idle) busy_since_ = std::chrono::steady_clock::now();
        backend_->flush();
    }
}

void io_manager::finish(chunk& c) {
    if (c.bounce >= 0) {
        free_bounce_.push_back(c.bounce);
        c.bounce = -1;
    }
    request& r = *c.req;
    if (--r.open == 0) {
        r.done = true;
        r.done_event.notify_all();
    }
}

void io_manager::fail(chunk& c, std::string message) {
    if (c.req->failure) finish(c);
    else fail(c, std::make_exception_ptr(error(std::move(message))));
}

void io_manager::fail(chunk& c, const std::exception_ptr& e) {
    if (!c.req->failure) c.req->failure = e;
    finish(c);
}

void io_manager::on_complete(std::uint64_t tag, int res) {
    chunk& c = *reinterpret_cast<chunk*>(tag);
    if (--in_flight_ == 0) busy_ += std::chrono::steady_clock::now() - busy_since_;
    const read_piece& p = c.req->pieces[static_cast<std::size_t>(c.piece)];
    auto short_file = [&] {
        struct stat st{};
        const long long size = ::fstat(c.fd, &st) == 0 ? static_cast<long long>(st.st_size) : -1;
        fail(c, p.path.string() + ": file is shorter than asked: " + std::to_string(p.dst.size()) +
                    " bytes at offset " + std::to_string(p.offset) + " need " +
                    std::to_string(p.offset + p.dst.size()) + " bytes, the file has " + std::to_string(size));
    };
    if (res == -EAGAIN || res == -EINTR) {
        pending_.push_front(c);  // retried first, as io_uring-cp does
    } else if (res < 0) {
        fail(c, p.path.string() + ": read of " + std::to_string(c.read_len - c.got) + " bytes at offset " +
                    std::to_string(c.read_off + c.got) + " failed: " + std::strerror(-res));
    } else if (res == 0) {
        short_file();
    } else {
        c.got += static_cast<std::size_t>(res);
        if (c.got >= c.needed) {
            if (c.direct)
                std::memcpy(c.dst, bounce_[static_cast<std::size_t>(c.bounce)].data() + (c.want_off - c.read_off),
                            c.want_len);
            bytes_read_ += c.want_len;
            finish(c);
        } else if (c.direct && c.got % direct_alignment != 0) {
            short_file();  // O_DIRECT stops short only at the end of the file
        } else {
            pending_.push_front(c);  // a short read: the rest is queued again
        }
    }
    pump();
}

}  // namespace tvvr::io
