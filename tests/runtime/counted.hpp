// A payload that counts its instances and copies (after cppcoro's `counted`): proves that
// messages are moved, never copied, and that none leak, whatever path they take.
#pragma once

#include <atomic>

namespace tvvr::testing {

struct counted {
    // Relaxed is enough: the tests read these only after every thread that touched them joined.
    static inline std::atomic<int> live{0};
    static inline std::atomic<int> copies{0};
    static void reset() {
        live = 0;
        copies = 0;
    }

    int value = -1;
    counted() { ++live; }
    explicit counted(int v) : value(v) { ++live; }
    counted(const counted& o) : value(o.value) {
        ++live;
        ++copies;
    }
    counted(counted&& o) noexcept : value(o.value) { ++live; }
    counted& operator=(const counted& o) {
        value = o.value;
        ++copies;
        return *this;
    }
    counted& operator=(counted&& o) noexcept {
        value = o.value;
        return *this;
    }
    ~counted() { --live; }
};

// A message as the pipeline sends them: the time step it belongs to, who sent it, a sequence
// number per sender, and a moved payload.
struct test_message {
    int step = -1;
    int from = -1;
    int seq = -1;
    counted payload;
};

}  // namespace tvvr::testing
