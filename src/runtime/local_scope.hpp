// Structured concurrency on one node: stages started together end before their owner goes.
#pragma once

#include <limits>
#include <utility>

#include <asio/awaitable.hpp>
#include <asio/redirect_error.hpp>
#include <asio/steady_timer.hpp>
#include <asio/use_awaitable.hpp>

#include "runtime/machine.hpp"
#include "runtime/mailbox.hpp"

namespace tvvr::runtime {

// Counts the stages a coroutine started on its own node, so that it can wait for all of them
// before the state they refer to goes away, whether it ends normally or by an exception.
//
// Node-local: spawn, the stages' ends and join all run on one node's thread, so the counter
// needs no atomics. The timer is only a wake-up: it never expires, join() waits on it and the
// last stage to end cancels it.
class local_scope {
public:
    explicit local_scope(asio::any_io_executor ex) : wake_(ex, asio::steady_timer::time_point::max()) {}
    local_scope(const local_scope&) = delete;
    local_scope& operator=(const local_scope&) = delete;

    // Starts `stage` on `node` (which must be the caller's own node) as part of machine `m`'s run.
    void spawn(machine& m, int node, asio::awaitable<void> stage) {
        ++live_;
        m.spawn(node, watch(std::move(stage)));
    }

    // Suspends until every stage spawned so far has ended (normally or not).
    asio::awaitable<void> join() {
        while (live_ > 0) {
            asio::error_code ignored;  // operation_aborted: a stage ended
            co_await wake_.async_wait(asio::redirect_error(asio::use_awaitable, ignored));
        }
    }
    int live() const { return live_; }

private:
    asio::awaitable<void> watch(asio::awaitable<void> stage) {
        struct on_end {
            local_scope* s;
            ~on_end() {
                if (--s->live_ == 0) s->wake_.cancel();
            }
        } guard{this};
        co_await std::move(stage);
    }

    asio::steady_timer wake_;
    int live_ = 0;
};

// A counting semaphore for the coroutines of one node (all on its thread: no atomics). release()
// is synchronous, so a stage can give its permit back from a destructor when it ends by an
// exception; acquire() throws `stopped` once close() was called, so nobody waits on a run that
// is winding down.
class local_semaphore {
public:
    local_semaphore(asio::any_io_executor ex, int permits)
        : wake_(ex, asio::steady_timer::time_point::max()), permits_(permits) {}

    asio::awaitable<void> acquire() {
        while (permits_ == 0 && !closed_) {
            asio::error_code ignored;
            co_await wake_.async_wait(asio::redirect_error(asio::use_awaitable, ignored));
        }
        if (closed_) throw stopped{};
        --permits_;
    }
    void release() {
        ++permits_;
        wake_.cancel();
    }
    void close() {
        closed_ = true;
        wake_.cancel();
    }

private:
    asio::steady_timer wake_;
    int permits_;
    bool closed_ = false;
};

}  // namespace tvvr::runtime
