// Bounded mailboxes: the only way data crosses between nodes. Sending to a full mailbox
// suspends the sender (back-pressure); receiving from an empty one suspends the receiver.
#pragma once

#include <asio/associated_executor.hpp>
#include <asio/async_result.hpp>
#include <asio/awaitable.hpp>
#include <asio/post.hpp>
#include <asio/use_awaitable.hpp>
#include <cstddef>
#include <deque>
#include <exception>
#include <mutex>
#include <new>
#include <optional>
#include <utility>

#include "common/out_of_memory.hpp"
#include "runtime/unique_function.hpp"

namespace tvvr::runtime {

// Thrown inside a coroutine whose send or receive was cut short because the run is stopping
// (an error elsewhere, or a stop request). It is not an error of its own: the machine never
// reports it as the cause of a failed run.
struct stopped : std::exception {
    const char* what() const noexcept override { return "the run was stopped"; }
};

// The one `stopped` that every close hands its waiters, made before main: making an exception
// object where memory has run out can fail (std::terminate inside std::make_exception_ptr).
inline const std::exception_ptr stopped_exception = std::make_exception_ptr(stopped{});

// A bounded FIFO of messages of type T, owned by the node that receives from it.
//
// Ownership: send() takes the message by value; from then on the mailbox, and after
// receive() the receiver, owns it. The sender never sees it again. Nothing is copied: T
// only needs to be movable (a payload is typically a std::vector or a unique_ptr).
//
// Order: messages are received in the order their send() calls were admitted; a sender
// that awaits each send before the next therefore has its messages received in FIFO order.
//
// Threads: send() may be awaited by any coroutine on any node; receive() by coroutines of
// one node at a time. Waiting coroutines are resumed through their own executor (post), so
// a node's thread never runs another node's code and nothing blocks a thread.
//
// The lock guards only the queue and the waiter lists and is never held while user code
// runs; it is the one mutex this design needs (STYLE.md: none outside src/runtime/).
template <class T>
class mailbox {
public:
    explicit mailbox(std::size_t capacity) : capacity_(capacity < 1 ? 1 : capacity) {}
    mailbox(const mailbox&) = delete;
    mailbox& operator=(const mailbox&) = delete;

    // Suspends while the mailbox is full. Throws `stopped` once the mailbox is closed;
    // the message is then destroyed (not leaked).
    asio::awaitable<void> send(T msg) {
        if (try_send(msg)) co_return;
        co_await asio::async_initiate<decltype(asio::use_awaitable), void(std::exception_ptr)>(
            [this](auto handler, T m) { this->wait_send(std::move(handler), std::move(m)); }, asio::use_awaitable,
            std::move(msg));
    }

    // Suspends while the mailbox is empty. Throws `stopped` once the mailbox is closed.
    // Several coroutines of the owning node may wait at once; they are served in the order
    // they started waiting.
    asio::awaitable<T> receive() {
        if (std::optional<T> got = try_receive()) co_return std::move(*got);
        co_return co_await asio::async_initiate<decltype(asio::use_awaitable), void(std::exception_ptr, T)>(
            [this](auto handler) { this->wait_receive(std::move(handler)); }, asio::use_awaitable);
    }

    // Wakes every waiter with `stopped` and destroys queued messages. Any thread may call it;
    // calling it twice is harmless. Later sends and receives throw `stopped` at once.
    //
    // Allocates nothing (it runs where memory has run out: a stop hook, a node's router): it
    // used to swap the lists into fresh local deques, and libstdc++'s deque allocates when it is
    // made, so a close could throw bad_alloc half done and leave a frame task waiting for ever.
    // Once closed_ is set no other thread touches the queue or the waiter lists (each call looks
    // at closed_ first, under the lock, and throws `stopped`), so the first close works on them
    // outside the lock.
    void close() {
        {
            std::lock_guard lock(mutex_);
            if (closed_) return;
            closed_ = true;
        }
        for (auto& s : senders_) s.complete(stopped_exception);
        for (auto& r : receivers_) r.complete(stopped_exception, T{});
        senders_.clear();
        receivers_.clear();
        queue_.clear();
    }

    // The largest number of messages that were queued at once (waiting senders not counted).
    std::size_t max_occupancy() const {
        std::lock_guard lock(mutex_);
        return max_occupancy_;
    }
    std::size_t capacity() const { return capacity_; }

private:
    struct send_waiter {
        T msg;
        unique_function<void(std::exception_ptr)> complete;
    };
    struct recv_waiter {
        unique_function<void(std::exception_ptr, T)> complete;
    };
    using lock_t = std::unique_lock<std::mutex>;

    // A waiter's handler, owned until it is invoked. One that is lost instead (a post that could
    // not allocate, a waiter list that could not grow) is leaked, never destroyed: destroying an
    // Asio handler that still owns a suspended coroutine posts the unwinding of that coroutine's
    // stack to its node, which can run it while another thread is on its way out of the last
    // net, destructors running on state the exit is leaving behind. With this alone, the
    // allocation-failure sweep with a slowed exit went from 12 crashes to 3 (session 10); the
    // rest were local_scope's. The run ends on such a loss anyway (common/out_of_memory.hpp), so
    // the leak lives only until the exit.
    template <class Handler>
    class kept_handler {
    public:
        explicit kept_handler(Handler h) noexcept : h_(std::move(h)) {}
        kept_handler(kept_handler&& o) noexcept : h_(std::move(o.h_)), live_(o.live_) { o.live_ = false; }
        kept_handler& operator=(kept_handler&&) = delete;
        ~kept_handler() {
            if (!live_) h_.~Handler();  // invoked or moved from: owns no coroutine any more
        }
        auto executor() const noexcept { return asio::get_associated_executor(h_); }
        template <class... Args>
        void operator()(Args&&... args) {
            live_ = false;
            std::move(h_)(std::forward<Args>(args)...);
        }

    private:
        union {
            Handler h_;
        };
        bool live_ = true;
    };

    // Completion always goes through the waiter's executor: a coroutine resumes only on its node.
    // The post allocates; when it cannot, the waiter's handler is gone and its coroutine can
    // never resume, so the run could neither finish nor stop: it ends as one line
    // (common/out_of_memory.hpp) instead of hanging or, on a stop, std::terminate.
    template <class Handler>
    static auto resume_later(Handler h) {
        return [h = kept_handler<Handler>(std::move(h))](auto&&... args) mutable {
            auto ex = h.executor();
            try {
                asio::post(ex, [h = std::move(h), ... a = std::forward<decltype(args)>(args)]() mutable {
                    h(std::move(a)...);
                });
            } catch (const std::bad_alloc&) {
                die_of_memory(TVVR_OOM_MESSAGE("while waking a coroutine that waits for a message"));
            }
        };
    }

    // With the lock held: hands `msg` to the oldest waiting receiver or queues it, when
    // possible. Returns whether it was admitted; a receiver to complete (outside the lock) is
    // left in `to_wake`. Throws `stopped` when closed.
    bool admit_locked(T& msg, std::optional<recv_waiter>& to_wake) {
        if (closed_) throw stopped{};
        if (!receivers_.empty()) {
            to_wake.emplace(std::move(receivers_.front()));
            receivers_.pop_front();
            return true;
        }
        if (queue_.size() < capacity_ && senders_.empty()) {
            queue_.push_back(std::move(msg));
            if (queue_.size() > max_occupancy_) max_occupancy_ = queue_.size();
            return true;
        }
        return false;
    }

    // With the lock held: takes the oldest message, admitting the oldest waiting sender in its
    // place (that sender is left in `to_wake`). Nothing when empty. Throws `stopped` when closed.
    // The one step that allocates (the sender's message onto the queue, a new block of the
    // deque) comes first: failing, it changes nothing (push_back's strong guarantee) and the
    // receiver gets the bad_alloc. Taken after the pop, it lost the message taken and the
    // sender's, and left that sender waiting for ever (session 11's single-failure sweep: a hang
    // with every loop idle).
    std::optional<T> take_locked(std::optional<send_waiter>& to_wake) {
        if (closed_) throw stopped{};
        std::optional<T> got;
        if (!queue_.empty()) {
            if (!senders_.empty()) queue_.push_back(std::move(senders_.front().msg));
            got.emplace(std::move(queue_.front()));
            queue_.pop_front();
            if (!senders_.empty()) {
                to_wake.emplace(std::move(senders_.front()));
                senders_.pop_front();
            }
        } else if (!senders_.empty()) {
            to_wake.emplace(std::move(senders_.front()));
            senders_.pop_front();
            got.emplace(std::move(to_wake->msg));
        }
        return got;
    }

    bool try_send(T& msg) {
        std::optional<recv_waiter> to_wake;
        {
            lock_t lock(mutex_);
            if (!admit_locked(msg, to_wake)) return false;
        }
        if (to_wake) to_wake->complete(nullptr, std::move(msg));  // handed over, never queued
        return true;
    }

    std::optional<T> try_receive() {
        std::optional<send_waiter> to_wake;
        std::optional<T> got;
        {
            lock_t lock(mutex_);
            got = take_locked(to_wake);
        }
        if (to_wake) to_wake->complete(nullptr);
        return got;
    }

    // Slow paths: the state may have changed since the try_ failed, so look again under the lock.
    template <class Handler>
    void wait_send(Handler handler, T msg) {
        auto done = resume_later(std::move(handler));
        std::optional<recv_waiter> to_wake;
        try {
            lock_t lock(mutex_);
            if (!admit_locked(msg, to_wake)) {
                senders_.push_back(send_waiter{std::move(msg), std::move(done)});
                return;
            }
        } catch (const stopped&) {
            done(std::current_exception());
            return;
        }
        if (to_wake) to_wake->complete(nullptr, std::move(msg));
        done(std::exception_ptr{});
    }

    template <class Handler>
    void wait_receive(Handler handler) {
        auto done = resume_later(std::move(handler));
        std::optional<send_waiter> to_wake;
        std::optional<T> got;
        try {
            lock_t lock(mutex_);
            got = take_locked(to_wake);
            if (!got) {
                receivers_.push_back(recv_waiter{std::move(done)});
                return;
            }
        } catch (const stopped&) {
            done(std::current_exception(), T{});
            return;
        }
        if (to_wake) to_wake->complete(nullptr);
        done(std::exception_ptr{}, std::move(*got));
    }

    const std::size_t capacity_;
    mutable std::mutex mutex_;
    std::deque<T> queue_;
    std::deque<send_waiter> senders_;
    std::deque<recv_waiter> receivers_;
    std::size_t max_occupancy_ = 0;
    bool closed_ = false;
};

}  // namespace tvvr::runtime
