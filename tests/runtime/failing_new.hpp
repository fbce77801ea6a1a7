// Allocation failure on demand inside the runtime tests: while a failing_allocations object
// lives, every ::operator new of its thread throws std::bad_alloc, as it does when memory has run
// out (failing_new.cpp replaces the global operator new and delete of this test binary). Other
// threads, and the thread once the object is gone, allocate as usual.
//
// Under ASan or TSan the sanitizer's runtime owns operator new and delete, so nothing is replaced
// and the tests that need failures are skipped (allocation_failures_available).
#pragma once

#include "support/sanitizers.hpp"

namespace tvvr::testing {

extern thread_local int allocations_failing;

struct failing_allocations {
    failing_allocations() { ++allocations_failing; }
    ~failing_allocations() { --allocations_failing; }
    failing_allocations(const failing_allocations&) = delete;
    failing_allocations& operator=(const failing_allocations&) = delete;
};

inline boost::test_tools::assertion_result allocation_failures_available(boost::unit_test::test_unit_id) {
    return tvvr::test::not_under_shadow_sanitizer(
        "under ASan or TSan the sanitizer owns operator new: allocations cannot be made to fail here");
}

}  // namespace tvvr::testing
