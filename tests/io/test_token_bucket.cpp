// The bandwidth limit's token bucket, driven by a fake clock: no sleeps.
#include <boost/test/unit_test.hpp>

#include <cmath>

#include "io/token_bucket.hpp"

using tvvr::io::token_bucket;

BOOST_AUTO_TEST_SUITE(token_bucket_)

BOOST_AUTO_TEST_CASE(a_long_transfer_is_held_within_one_percent_of_the_rate) {
    for (double rate : {1e6, 25e6, 400e6}) {
        for (std::uint64_t chunk : {4096ull, 1ull << 20, 3333333ull}) {
            double now = 0;  // the fake clock
            token_bucket b(rate, static_cast<double>(chunk), now);
            std::uint64_t sent = 0;
            // long: 20 s at the rate, and at least 200 bursts (one burst passes free)
            const std::uint64_t total = std::max<std::uint64_t>(static_cast<std::uint64_t>(rate * 20), 200 * chunk);
            while (sent < total) {
                now += b.delay(now);  // the host waits exactly as long as asked
                BOOST_REQUIRE(b.delay(now) == 0.0);
                b.take(chunk, now);
                sent += chunk;
                now += 1e-6;  // some time passes in the read itself
            }
            // the transfer ends when its last chunk is paid for
            const double measured = static_cast<double>(sent) / (now + b.delay(now));
            BOOST_TEST(std::abs(measured / rate - 1) < 0.01, "rate " << rate << " chunk " << chunk << ": " << measured);
        }
    }
}

BOOST_AUTO_TEST_CASE(a_full_bucket_lets_one_burst_through_then_waits_for_the_debt) {
    token_bucket b(1000, 500, 0);
    BOOST_TEST(b.delay(0) == 0.0);
    b.take(2000, 0);  // larger than the burst: let through, leaves a debt of 1500 bytes
    BOOST_TEST(std::abs(b.delay(0) - 1.5) < 1e-12);
    BOOST_TEST(std::abs(b.delay(1.0) - 0.5) < 1e-12);
    BOOST_TEST(b.delay(1.5) == 0.0);
    // an idle bucket refills only up to the burst
    BOOST_TEST(b.delay(100) == 0.0);
    b.take(501, 100);
    BOOST_TEST(std::abs(b.delay(100) - 0.001) < 1e-12);
}

BOOST_AUTO_TEST_SUITE_END()
