// Pinning is real: the kernel reports the core a thread was pinned to.
#include <boost/test/unit_test.hpp>
#include <thread>

#include "runtime/pinning.hpp"

using namespace tvvr::runtime;

BOOST_AUTO_TEST_SUITE(pinning)

BOOST_AUTO_TEST_CASE(a_pinned_thread_reports_exactly_its_core) {
    const auto cores = usable_cores();
    BOOST_REQUIRE(!cores.empty());
    for (int core : cores) {
        std::vector<int> seen;
        bool ok = false;
        std::thread t([&] {
            ok = pin_this_thread(core);
            seen = this_thread_affinity();
        });
        t.join();
        BOOST_TEST(ok);
        BOOST_TEST(seen == std::vector<int>{core});
    }
}

BOOST_AUTO_TEST_SUITE_END()
