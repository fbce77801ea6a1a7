// A counting semaphore for the coroutines of one node: how a node bounds its steps in flight.
#pragma once

#include <asio/awaitable.hpp>

#include "runtime/event.hpp"
#include "runtime/mailbox.hpp"

namespace tvvr::runtime {

// All of its calls run on one node's thread: no atomics. release() is synchronous, so a stage
// can give its permit back from a destructor when it ends by an exception; acquire() throws
// `stopped` once close() was called, so nobody waits on a run that is winding down.
class local_semaphore {
public:
    local_semaphore(asio::any_io_executor ex, int permits) : changed_(ex), permits_(permits) {}
    local_semaphore(const local_semaphore&) = delete;
    local_semaphore& operator=(const local_semaphore&) = delete;

    // Takes a permit, waiting while there is none. Throws `stopped` once closed.
    asio::awaitable<void> acquire() {
        while (permits_ == 0 && !closed_) co_await changed_.wait();
        if (closed_) throw stopped{};
        --permits_;
    }
    void release() {
        ++permits_;
        changed_.notify_all();
    }
    // Wakes every waiter with `stopped`; later acquires throw at once.
    void close() {
        closed_ = true;
        changed_.notify_all();
    }
    int available() const { return permits_; }

private:
    event changed_;
    int permits_;
    bool closed_ = false;
};

}  // namespace tvvr::runtime
