// Structured concurrency on one node: stages started together end before their owner goes.
#pragma once

#include <utility>

#include <asio/awaitable.hpp>

#include "common/out_of_memory.hpp"
#include "runtime/event.hpp"
#include "runtime/machine.hpp"

namespace tvvr::runtime {

// Counts the stages a coroutine started on its own node, so that it can wait for all of them
// before the state they refer to goes away, whether it ends normally or by an exception.
//
// Node-local: spawn, the stages' ends and join all run on one node's thread, so the counter
// needs no atomics.
class local_scope {
public:
    explicit local_scope(asio::any_io_executor ex) : ended_(ex) {}
    local_scope(const local_scope&) = delete;
    local_scope& operator=(const local_scope&) = delete;
    // Gone with stages still running, the owner's state they refer to would be freed under them
    // (heap corruption, then SIGSEGV). The owners catch everything between spawn and join, so
    // the one way here is a join() that could not even start: no memory for its coroutine frame
    // or its wait. The run then ends as one line (common/out_of_memory.hpp), the state intact.
    ~local_scope() {
        if (live_ > 0) die_of_memory(TVVR_OOM_MESSAGE("while waiting for a node's stages to end"));
    }

    // Starts `stage` on `node` (which must be the caller's own node) as part of machine `m`'s run.
    // When it cannot start (no memory for the coroutine frames) the caller gets the exception
    // and the stage does not count: join() must not wait for a stage that never ran.
    void spawn(machine& m, int node, asio::awaitable<void> stage) {
        ++live_;
        try {
            m.spawn(node, watch(std::move(stage)));
        } catch (...) {
            --live_;
            throw;
        }
    }

    // Suspends until every stage spawned so far has ended (normally or not).
    asio::awaitable<void> join() {
        while (live_ > 0) co_await ended_.wait();
    }
    int live() const { return live_; }

private:
    asio::awaitable<void> watch(asio::awaitable<void> stage) {
        struct on_end {
            local_scope* s;
            ~on_end() {
                if (--s->live_ == 0) s->ended_.notify_all();
            }
        } guard{this};
        co_await std::move(stage);
    }

    event ended_;  // the last live stage ended
    int live_ = 0;
};

}  // namespace tvvr::runtime
