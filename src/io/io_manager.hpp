// The host's I/O manager: one serial reader (one ring) that fills caller buffers from files.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <asio/awaitable.hpp>
#include <asio/io_context.hpp>
#include <asio/steady_timer.hpp>

#include "io/backend.hpp"
#include "io/buffer.hpp"
#include "io/token_bucket.hpp"

namespace tvvr::io {

struct io_options {
    backend_kind backend = backend_kind::automatic;
    bool direct = false;             // O_DIRECT through aligned bounce buffers; buffered where refused
    double bandwidth_mbps = 0;       // limit in MB/s (10^6 bytes); 0 = unlimited
    std::size_t chunk_bytes = 1 << 20;  // reads are split into chunks of at most this (rounded to 4096)
    unsigned queue_depth = 16;          // chunks in flight at most (1 .. 4096)
};

// One piece of a request: fill `dst` with the bytes at [offset, offset + dst.size()) of `path`.
struct read_piece {
    std::filesystem::path path;
    std::uint64_t offset = 0;
    std::span<std::byte> dst;
};

// Lives on one asio::io_context (the host's) run by one thread; every member is host-thread
// only. Destroy it after every read has completed and before the context.
class io_manager {
public:
    // Probes the backend. `automatic` uses io_uring and falls back to the pread thread when ring
    // setup fails with EPERM, ENOSYS or EINVAL, saying so once on stderr; `uring` then throws.
    // `opts` must be valid (chunk_bytes at most 1 GiB; the plan checks). Tests only:
    // `fake_ring_errno` != 0 makes ring setup fail with that errno.
    io_manager(asio::io_context& host, io_options opts, int fake_ring_errno = 0);
    ~io_manager();
    io_manager(const io_manager&) = delete;
    io_manager& operator=(const io_manager&) = delete;

    backend_kind backend() const;
    asio::io_context& context() const { return host_; }
    const io_options& options() const { return opts_; }

    // Reads exactly dst.size() bytes at `offset` of `path` into dst. `path` and `dst` must stay
    // valid until the awaitable completes (co_await it directly). Completes when every byte is
    // there; short reads are re-queued and -EAGAIN retried. A file shorter than asked is a
    // tvvr::error naming the file, the offset and the sizes; so is any other read error.
    asio::awaitable<void> read(const std::filesystem::path& path, std::uint64_t offset, std::span<std::byte> dst);
    // The same for several pieces at once, all in flight together (one node's bricks of a step).
    // Out of memory before its first chunk is queued, it throws; once chunks are queued it
    // returns only after every one has completed, and a small allocation failing then ends the
    // process through the last net (docs/io.md, "Out of memory").
    asio::awaitable<void> read_many(std::vector<read_piece> pieces);

    // Stops reading: every chunk not yet submitted, now or later, fails its request with "read
    // cancelled", and the bandwidth limit's timer is cancelled, so a slow limit (or a huge debt)
    // cannot keep the host's loop alive after a stop. Reads already in flight complete. Host only.
    void cancel();

    // Metrics: bytes delivered so far, and the time during which at least one read was in flight.
    std::uint64_t bytes_read() const { return bytes_read_; }
    std::chrono::duration<double> busy_time() const;
    // Whether the direct-I/O bounce buffers are registered with the ring (fixed-buffer reads).
    bool buffers_registered() const { return registered_; }

private:
    struct request;
    struct chunk;
    void pump();
    void on_complete(std::uint64_t tag, int res);
    void fail(chunk& c, std::string message);
    void fail(chunk& c, const std::exception_ptr& e);  // allocates nothing
    void finish(chunk& c);
    int open_file(const std::filesystem::path& path, bool& direct);
    double now_s() const;

    asio::io_context& host_;
    io_options opts_;
    std::unique_ptr<io::backend> backend_;
    // Chunks waiting to be submitted, linked through the chunks themselves: queueing a read (or
    // queueing it again after a short read) allocates nothing, so it cannot fail half done with
    // some of a request's chunks queued and the request gone.
    struct chunk_queue {
        chunk* head = nullptr;
        chunk* tail = nullptr;
        bool empty() const { return head == nullptr; }
        chunk& front() const { return *head; }
        void push_back(chunk& c) noexcept;
        void push_front(chunk& c) noexcept;
        void pop_front() noexcept;
    };
    chunk_queue pending_;
    unsigned in_flight_ = 0;
    std::vector<aligned_buffer> bounce_;  // direct I/O: one per chunk in flight
    std::vector<int> free_bounce_;
    bool registered_ = false;
    bool said_direct_refused_ = false;
    std::optional<token_bucket> bucket_;
    asio::steady_timer throttle_;
    bool throttle_armed_ = false;
    bool cancelled_ = false;
    std::exception_ptr cancel_error_;  // made by cancel() before anything changes: failing queued chunks allocates nothing
    std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
    std::chrono::steady_clock::time_point busy_since_{};
    std::chrono::steady_clock::duration busy_{};
    std::uint64_t bytes_read_ = 0;
    std::shared_ptr<int> alive_ = std::make_shared<int>(0);
};

}  // namespace tvvr::io
