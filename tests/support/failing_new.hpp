// Allocation failure on demand inside a unit test binary that links failing_new.cpp (runtime,
// output): while a failing_allocations object lives, its thread's ::operator new throws
// std::bad_alloc, as it does when memory has run out: every call, or from the n-th call on for
// `count` calls. failing_new.cpp replaces the binary's global operator new and delete. Other
// threads, and the thread once the object is gone, allocate as usual.
//
// Under ASan or TSan the sanitizer's runtime owns operator new and delete, so nothing is replaced
// and the tests that need failures are skipped (allocation_failures_available).
#pragma once

#include "support/sanitizers.hpp"

namespace tvvr::testing {

// This thread's plan: calls numbered from 0 while `armed`; [from, from + count) fail.
struct allocation_plan {
    bool armed = false;
    long calls = 0, from = 0, count = 0;
};
extern thread_local allocation_plan allocations;

struct failing_allocations {
    // Every allocation fails; or those from the `from`-th on, `count` of them.
    explicit failing_allocations(long from = 0, long count = 1L << 62) { allocations = {true, 0, from, count}; }
    ~failing_allocations() { allocations = {}; }
    failing_allocations(const failing_allocations&) = delete;
    failing_allocations& operator=(const failing_allocations&) = delete;
    // The allocations made (or refused) so far under this object.
    static long calls() { return allocations.calls; }
};

inline boost::test_tools::assertion_result allocation_failures_available(boost::unit_test::test_unit_id) {
    return tvvr::test::not_under_shadow_sanitizer(
        "under ASan or TSan the sanitizer owns operator new: allocations cannot be made to fail here");
}

}  // namespace tvvr::testing
