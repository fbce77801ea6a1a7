// A stop asked for by SIGINT or SIGTERM in work that runs outside the pipeline (tvvr convert,
// tvvr synth): the handler (app/signals.cpp) only stores the signal; the work polls it at safe
// points (between steps, between z-slices, every 16 MiB written) and unwinds with
// stopped_by_signal, so every temporary is removed on the way out (write_file.hpp) and the
// process exits 128 + the signal. The pipeline has its own stop (runtime::machine).
#pragma once

#include <atomic>
#include <exception>

namespace tvvr {

// The signal that asked the work to stop, 0 while none did. Written by a signal handler:
// lock-free, so the store is async-signal-safe.
inline std::atomic<int> stop_signal{0};
static_assert(std::atomic<int>::is_always_lock_free);

// Not a tvvr::error: nothing may take it for a bad input (--on-error skip, a fallback).
struct stopped_by_signal : std::exception {
    int signal;
    explicit stopped_by_signal(int s) : signal(s) {}
    const char* what() const noexcept override { return "stopped by a signal"; }
};

inline void throw_if_stop_requested() {
    if (const int s = stop_signal.load(std::memory_order_relaxed)) throw stopped_by_signal(s);
}

}  // namespace tvvr
