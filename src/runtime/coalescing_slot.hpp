// A one-value hand-off between two threads where a new value merges into the one not yet taken,
// so a slow consumer never holds the producer back and never makes the slot grow.
#pragma once

#include <mutex>
#include <optional>
#include <utility>

namespace tvvr::runtime {

// Any thread may put, any thread may take. The mutex guards only moves of T (and the merge the
// producer passes, which must be short and must not block): it is never held while the consumer
// works on a value, so the producer waits at most for one move, never for the consumer.
template <class T>
class coalescing_slot {
public:
    // Stores `v`, or merges it into the value already waiting with merge(waiting, std::move(v)).
    // Returns true when the slot was empty: the caller should wake the consumer (exactly one
    // wake-up per value the consumer will take, so wake-ups are bounded too).
    template <class Merge>
    bool put(T v, Merge&& merge) {
        std::lock_guard lock(mutex_);
        if (!value_) {
            value_.emplace(std::move(v));
            return true;
        }
        merge(*value_, std::move(v));
        return false;
    }

    // The waiting value, leaving the slot empty; nullopt when there is none.
    std::optional<T> take() {
        std::lock_guard lock(mutex_);
        std::optional<T> out = std::move(value_);
        value_.reset();
        return out;
    }

private:
    std::mutex mutex_;
    std::optional<T> value_;
};

}  // namespace tvvr::runtime
