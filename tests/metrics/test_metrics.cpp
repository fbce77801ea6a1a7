// Derived metrics against numbers computed by hand from small hand-built event logs.
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <limits>

#include "common/error.hpp"
#include "metrics/metrics.hpp"

using namespace tvvr::metrics;

namespace {

constexpr double nan_ = std::numeric_limits<double>::quiet_NaN();

frame_record frame(int step, double read_start, double distributed, double assembled, double written) {
    frame_record f;
    f.step = step;
    f.group = step % 2;
    f.read_start = read_start;
    f.read_end = read_start + 0.5 * (distributed - read_start);
    f.distributed = distributed;
    f.init_end = distributed + 0.1;
    f.raycast_end = distributed + 0.2;
    f.composite_end = distributed + 0.3;
    f.assembled = assembled;
    f.written = written;
    return f;
}

// Four frames appearing at 3, 4, 6, 9 (written), listed out of order.
// Gaps 1, 2, 3: mean 2, population sd sqrt(2/3).
run_log four_frames() {
    run_log log;
    log.frames = {frame(2, 2.0, 3.0, 5.5, 6.0), frame(0, 0.0, 1.0, 2.5, 3.0),
                  frame(3, 3.0, 5.0, 8.5, 9.0), frame(1, 1.0, 2.0, 3.5, 4.0)};
    for (int n = 0; n < 2; ++n) {
        node_record r;
        r.node = n;
        r[stage::raycast] = 3.0 + n;  // 3 and 4
        r[stage::init] = 1.0;         // 1 and 1
        log.nodes.push_back(r);
    }
    log.host_io_busy = 4.5;
    return log;
}

}  // namespace

BOOST_AUTO_TEST_CASE(startup_is_the_first_appearance_and_overall_the_last) {
    const auto d = derive(four_frames());
    BOOST_TEST(d.frames == 4);
    BOOST_TEST(d.startup_latency_s == 3.0);
    BOOST_TEST(d.overall_s == 9.0);
}

BOOST_AUTO_TEST_CASE(interframe_delay_divides_by_the_n_minus_1_gaps) {
    const auto d = derive(four_frames());
    BOOST_TEST(d.interframe_s == 2.0, boost::test_tools::tolerance(1e-12));  // (9 - 3) / 3
}

BOOST_AUTO_TEST_CASE(gaps_are_taken_between_frames_sorted_by_appearance) {
    const auto d = derive(four_frames());
    BOOST_TEST(d.gap_max_s == 3.0, boost::test_tools::tolerance(1e-12));
    BOOST_TEST(d.gap_spread_s == std::sqrt(2.0 / 3.0), boost::test_tools::tolerance(1e-12));
}

BOOST_AUTO_TEST_CASE(t_io_is_the_reads_own_duration_and_the_wait_after_it_is_apart) {
    auto log = four_frames();
    // read_end - read_start: 0.5, 0.5, 0.5, 1 -> 0.625; distributed - read_end the same here.
    auto d = derive(log);
    BOOST_TEST(d.t_io_mean_s == 0.625, boost::test_tools::tolerance(1e-12));
    BOOST_TEST(d.t_wait_mean_s == 0.625, boost::test_tools::tolerance(1e-12));
    // A step that waits 4 s for its group (the inbox full) moves t_wait, not t_io.
    log.frames[0].distributed += 4.0;
    d = derive(log);
    BOOST_TEST(d.t_io_mean_s == 0.625, boost::test_tools::tolerance(1e-12));
    BOOST_TEST(d.t_wait_mean_s == 1.625, boost::test_tools::tolerance(1e-12));
}

BOOST_AUTO_TEST_CASE(t_or_is_the_mean_over_steps_from_read_start) {
    const auto d = derive(four_frames());
    // appears - read_start: 3, 3, 4, 6 -> 4.
    BOOST_TEST(d.t_or_mean_s == 4.0, boost::test_tools::tolerance(1e-12));
}

BOOST_AUTO_TEST_CASE(utilisation_divides_busy_time_by_nodes_times_overall) {
    const auto d = derive(four_frames());
    BOOST_TEST(d.node_utilisation == 9.0 / (2 * 9.0), boost::test_tools::tolerance(1e-12));
    BOOST_TEST(d.io_utilisation == 0.5, boost::test_tools::tolerance(1e-12));
}

BOOST_AUTO_TEST_CASE(frames_appear_when_assembled_when_nothing_is_written) {
    auto log = four_frames();
    log.frames_written = false;
    for (auto& f : log.frames) f.written = nan_;
    const auto d = derive(log);
    BOOST_TEST(d.startup_latency_s == 2.5);
    BOOST_TEST(d.overall_s == 8.5);
    BOOST_TEST(d.interframe_s == 2.0, boost::test_tools::tolerance(1e-12));
}

BOOST_AUTO_TEST_CASE(a_single_frame_has_zero_interframe_delay_and_no_gaps) {
    run_log log;
    log.frames = {frame(0, 0.5, 1.0, 2.0, 2.5)};
    const auto d = derive(log);
    BOOST_TEST(d.startup_latency_s == 2.5);
    BOOST_TEST(d.overall_s == 2.5);
    BOOST_TEST(d.interframe_s == 0.0);
    BOOST_TEST(d.gap_max_s == 0.0);
    BOOST_TEST(d.gap_spread_s == 0.0);
    BOOST_TEST(d.node_utilisation == 0.0);  // no node records
}

BOOST_AUTO_TEST_CASE(a_frame_that_never_appeared_is_an_error_naming_its_step) {
    auto log = four_frames();
    log.frames[2].written = nan_;
    try {
        derive(log);
        BOOST_FAIL("expected an error");
    } catch (const tvvr::error& e) {
        BOOST_TEST(std::string(e.what()).find("step 3") != std::string::npos);
    }
}

BOOST_AUTO_TEST_CASE(an_empty_log_is_an_error) {
    BOOST_CHECK_THROW(derive(run_log{}), tvvr::error);
}
