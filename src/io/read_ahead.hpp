// Read-ahead over the I/O manager: up to K steps read ahead of the one being consumed, into a
// bounded pool of buffers that the consumer gives back.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <map>
#include <memory>
#include <vector>

#include <asio/awaitable.hpp>

#include "io/buffer.hpp"
#include "io/io_manager.hpp"
#include "runtime/event.hpp"

namespace tvvr::io {

// One contiguous range of one file; a step is one or more of them (a whole file, or one brick
// per node of a bricked store).
struct piece_spec {
    std::filesystem::path path;
    std::uint64_t offset = 0;
    std::uint64_t length = 0;
};
struct step_spec {
    std::vector<piece_spec> pieces;
    std::uint64_t bytes() const;
};

// A step as read: one buffer per piece (size() == piece length), and when its read ran.
// The buffers belong to the consumer, who hands each back with read_ahead::give_back on the
// host thread when done (it may move them to other nodes meanwhile and have them sent back).
struct step_data {
    int step = 0;
    std::vector<aligned_buffer> pieces;
    std::chrono::steady_clock::time_point read_start, read_end;
};

struct read_ahead_options {
    int depth = 0;       // K: steps read ahead of the one being consumed; 0 reads a step only when asked
    int pool_steps = 0;  // memory bound in steps of the largest size; 0 means depth + 2
    // Allocate and touch the whole pool (buffers shaped like the largest step's pieces) at
    // construction, so page faults happen at start-up rather than inside the timed reads.
    bool preallocate = true;
};

// Host thread only (one io_context run by one thread), like the io_manager it uses, which must
// outlive it. Steps are read in order, one at a time (the serial disk of the paper).
// Invariants: a step is read only once step - K has been asked for by next(); the bytes of
// buffers allocated (handed out, being filled, ready or pooled for reuse) never exceed
// pool_steps times the largest step. A reader that would exceed it waits for give_back.
class read_ahead {
public:
    // `pool`: buffers to start the pool with (e.g. those of an earlier read_ahead, see
    // take_pool); they count towards the bound, and preallocation only tops the pool up.
    // `preloaded`: steps (by index into `steps`) already read, e.g. by a scan of the series
    // (pipeline/range.hpp): next() hands them out as read and the reader skips them; their
    // buffers count towards the bound, so it must hold them (pool_steps).
    read_ahead(io_manager& io, std::vector<step_spec> steps, read_ahead_options opts,
               std::vector<aligned_buffer> pool = {}, std::map<int, step_data> preloaded = {});
    ~read_ahead();
    read_ahead(const read_ahead&) = delete;
    read_ahead& operator=(const read_ahead&) = delete;

    // The next step in order, once all of its bytes are in memory. Rethrows the read's
    // tvvr::error. Throws tvvr::error when every step has been returned.
    asio::awaitable<step_data> next();
    // Returns a buffer from a step_data to the pool.
    void give_back(aligned_buffer buffer);
    // Stops reading: the read in flight (if any) completes, no other starts, and next() throws
    // runtime::stopped instead of waiting. For a run that is winding down.
    void cancel();
    // Hands over the buffers now in the pool (given back and not reused), for a later read_ahead.
    std::vector<aligned_buffer> take_pool();
    // Completes once the reader has nothing to do: every step it may read now is read.
    asio::awaitable<void> idle();

    int size() const;
    int steps_read() const;           // steps whose read has completed (preloaded ones included)
    std::uint64_t bytes_allocated() const;  // handed out + ready + being read + pooled
    std::uint64_t bytes_bound() const;      // pool_steps * largest step

    struct state;  // shared with the reader coroutine, which may outlive this object by one read

private:
    std::shared_ptr<state> st_;
};

}  // namespace tvvr::io
