// A token bucket over an injected clock: the bandwidth limit that emulates a slow serial disk.
#pragma once

#include <algorithm>
#include <cstdint>

namespace tvvr::io {

// Tokens are bytes; they accrue at `rate` bytes per second up to `burst`. A take may drive the
// level below zero (a large request is let through whole); the next take then waits until the
// debt is paid. Over a long transfer the rate is therefore `rate` exactly, plus at most one burst.
// Times are seconds on any monotonic clock the caller chooses (tests pass a fake one).
class token_bucket {
public:
    token_bucket(double bytes_per_second, double burst_bytes, double now)
        : rate_(bytes_per_second), burst_(burst_bytes), tokens_(burst_bytes), last_(now) {}

    // Seconds from `now` until a take is allowed; 0 when it is allowed now.
    double delay(double now) {
        refill(now);
        const double wait = tokens_ >= 0 ? 0.0 : -tokens_ / rate_;
        return wait < 1e-9 ? 0.0 : wait;  // a waker that lands a rounding error early may go
    }
    // Takes n bytes' worth at `now`. Call only when delay(now) == 0.
    void take(std::uint64_t n, double now) {
        refill(now);
        tokens_ -= static_cast<double>(n);
    }
    double rate() const { return rate_; }

private:
    void refill(double now) {
        if (now > last_) {
            tokens_ = std::min(burst_, tokens_ + (now - last_) * rate_);
            last_ = now;
        }
    }
    double rate_, burst_, tokens_, last_;
};

}  // namespace tvvr::io
