// Whether this test binary runs under ASan or TSan, and the precondition of the tests that cannot
// run there: their runtimes reserve terabytes of shadow address space at start (so a child under
// ulimit -v cannot start) and own malloc and operator new (so allocations cannot be made to fail
// by a preload or a replaced operator new).
#pragma once

#include <boost/test/unit_test.hpp>

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define TVVR_UNDER_SHADOW_SANITIZER 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define TVVR_UNDER_SHADOW_SANITIZER 1
#endif
#endif

namespace tvvr::test {

// A Boost.Test precondition: true, or false with `why_not` as the reason for skipping.
inline boost::test_tools::assertion_result not_under_shadow_sanitizer(const char* why_not) {
#ifdef TVVR_UNDER_SHADOW_SANITIZER
    boost::test_tools::assertion_result r(false);
    r.message() << why_not;
    return r;
#else
    (void)why_not;
    return true;
#endif
}

}  // namespace tvvr::test
