// Calibration recovers the costs that built a synthetic event log, and its CSV round-trips.
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "common/error.hpp"
#include "model/calibration.hpp"
#include "model/simulate.hpp"

using namespace tvvr::model;
namespace fs = std::filesystem;
namespace tt = boost::test_tools;

namespace {

// A one-partition run: step s starts at s t_or; a cold first step takes 3x as long.
tvvr::metrics::run_log one_partition_run(int N, double t_io, double t_or, double t_read) {
    tvvr::metrics::run_log log;
    double t = 0.25;  // the run's set-up before the first read
    for (int s = 0; s < N; ++s) {
        const double k = s == 0 ? 3.0 : 1.0;
        tvvr::metrics::frame_record f{};
        f.step = s;
        f.read_start = t;
        f.read_end = t + k * t_read;
        f.distributed = t + k * t_io;
        f.assembled = t + k * t_or - 0.01;
        f.written = t + k * t_or;
        log.frames.push_back(f);
        t += k * t_or;
    }
    return log;
}

struct scratch {
    fs::path dir = fs::temp_directory_path() / ("tvvr-model-" + std::to_string(::getpid()));
    scratch() { fs::create_directories(dir); }
    ~scratch() { fs::remove_all(dir); }
};

}  // namespace

BOOST_AUTO_TEST_CASE(calibration_recovers_t_io_and_t_or_from_one_partition_runs) {
    const auto cal = calibrate({{4, one_partition_run(9, 0.8, 5.0, 0.3)},
                                {2, one_partition_run(9, 0.7, 9.0, 0.3)}});
    BOOST_TEST(cal.at(4).t_io == 0.8, tt::tolerance(1e-9));
    BOOST_TEST(cal.at(4).t_or == 5.0, tt::tolerance(1e-9));
    BOOST_TEST(cal.at(4).t_read == 0.3, tt::tolerance(1e-9));
    BOOST_TEST(cal.at(2).t_or == 9.0, tt::tolerance(1e-9));
}

BOOST_AUTO_TEST_CASE(calibration_recovers_the_costs_a_simulated_pipeline_ran_with) {
    // With K = 0 each step's read starts when its group is free, so no queueing enters t_or,
    // even with L = 4.
    const step_cost c{0.6, 4.0, 0.2};
    const auto cal = calibrate({{8, simulate(c, 40, 4, 0)}});
    BOOST_TEST(cal.at(8).t_io == 0.6, tt::tolerance(1e-9));
    BOOST_TEST(cal.at(8).t_or == 4.0, tt::tolerance(1e-9));
}

BOOST_AUTO_TEST_CASE(a_missing_group_size_is_an_error_listing_the_calibrated_ones) {
    calibration cal;
    cal.set(1, {1, 10, NAN});
    cal.set(4, {1, 4, NAN});
    try {
        cal.at(2);
        BOOST_FAIL("expected an error");
    } catch (const tvvr::error& e) {
        BOOST_TEST(std::string(e.what()) == "no calibration for group size 2 (calibrated: 1, 4)");
    }
}

BOOST_AUTO_TEST_CASE(t_or_below_t_io_is_refused) {
    calibration cal;
    BOOST_CHECK_THROW(cal.set(2, {3.0, 2.0, NAN}), tvvr::error);
}

BOOST_AUTO_TEST_CASE(calibration_csv_round_trips_with_and_without_t_read) {
    scratch s;
    calibration a;
    a.set(1, {0.5, 76.96, 0.25});
    a.set(32, {0.5, 4.137, 0.125});
    write_calibration_csv(s.dir / "c.csv", a);
    const auto b = read_calibration_csv(s.dir / "c.csv");
    BOOST_TEST(b.has_read_split());
    BOOST_TEST(b.at(32).t_or == 4.137);
    BOOST_TEST(b.at(32).t_read == 0.125);

    a.set(2, {0.5, 49.98, NAN});
    write_calibration_csv(s.dir / "c.csv", a);
    const auto c = read_calibration_csv(s.dir / "c.csv");
    BOOST_TEST(!c.has_read_split());
    BOOST_TEST(c.at(2).t_or == 49.98);
    BOOST_TEST(std::isnan(c.at(1).t_read));
}

BOOST_AUTO_TEST_CASE(a_calibration_csv_with_a_bad_row_names_file_and_line) {
    scratch s;
    {
        std::ofstream out(s.dir / "c.csv");
        out << "group_size,t_io,t_or\n1,0.5,76.96\n2,0.5\n";
    }
    try {
        read_calibration_csv(s.dir / "c.csv");
        BOOST_FAIL("expected an error");
    } catch (const tvvr::error& e) {
        BOOST_TEST(std::string(e.what()).find("c.csv:3") != std::string::npos);
    }
}

BOOST_AUTO_TEST_CASE(shared_cores_scale_the_group_work_by_how_many_nodes_share_a_core) {
    calibration cal;
    cal.set(1, {1.0, 9.0, 0.5});  // group work 8
    cal.set(2, {1.0, 5.0, 0.5});  // 4
    cal.set(4, {1.0, 4.0, 0.5});  // 3
    // P = 4 on 2 cores: every node count shares by 2 when all groups are busy; a group of 4
    // already shared by 2 in its own run, a group of 1 or 2 had cores to itself.
    const calibration shared = on_shared_cores(cal, 4, 2);
    BOOST_TEST(shared.at(1).t_or == 1.0 + 8.0 * 2, tt::tolerance(1e-12));
    BOOST_TEST(shared.at(2).t_or == 1.0 + 4.0 * 2, tt::tolerance(1e-12));
    BOOST_TEST(shared.at(4).t_or == 4.0, tt::tolerance(1e-12));
    BOOST_TEST(shared.at(1).t_io == 1.0);
    BOOST_TEST(shared.at(1).t_read == 0.5);
    // P no larger than the cores: the identity.
    const calibration own = on_shared_cores(cal, 4, 4);
    for (int p : {1, 2, 4}) BOOST_TEST(own.at(p).t_or == cal.at(p).t_or);
    BOOST_CHECK_THROW(on_shared_cores(cal, 4, 0), tvvr::error);
}

BOOST_AUTO_TEST_CASE(pipelined_calibration_recovers_the_costs_of_a_queued_run_where_steps_wait) {
    // CPU-bound (render 2 > I/O 0.75) and I/O-bound (render 0.5 < I/O 1.5) runs of the queued
    // simulator with L = 1: every step after the first waits in the inbox (or the host does),
    // so distributed - read_start is not t_io; the pipelined calibration still recovers it.
    for (const step_cost c : {step_cost{0.75, 2.75, 0.5}, step_cost{1.5, 2.0, 1.25}}) {
        const auto log = simulate_queued(c, 6, 1, 0, 1);
        const calibration cal = calibrate_pipelined({{1, log}, {2, simulate_queued(c, 3, 1, 0, 1)}});
        const bool cpu_bound = c.t_or - c.t_io > c.t_io;
        for (int p : {1, 2}) {
            BOOST_TEST_CONTEXT("t_io " << c.t_io << " p " << p) {
                BOOST_TEST(cal.at(p).t_read == c.t_read, tt::tolerance(1e-9));
                // CPU-bound, the distribution of the next step hides behind the render: t_io = t_read.
                BOOST_TEST(cal.at(p).t_io == (cpu_bound ? c.t_read : c.t_io), tt::tolerance(1e-9));
                BOOST_TEST(cal.at(p).t_or - cal.at(p).t_io == c.t_or - c.t_io, tt::tolerance(1e-9));
            }
        }
        if (cpu_bound)  // CPU-bound: one-step reading of the log counts the wait in t_or
            BOOST_TEST(calibrate(std::vector<std::pair<int, tvvr::metrics::run_log>>{{1, log}}).at(1).t_or > c.t_or + 0.1);
    }
    BOOST_CHECK_THROW(calibrate_pipelined({}), tvvr::error);
}

BOOST_AUTO_TEST_CASE(pipelined_calibration_leaves_out_the_cold_first_step_and_takes_steps_as_they_end) {
    // L = 1, t_read 0.25, 4 steps drawn by hand: the first step is cold (ends at 2.25), step 2
    // ends before step 1 (two steps in flight on a node), and the host shows steps 1-3 late and
    // together at 3.5 (its thread was busy): the group's time is read off its own ends, 2.25,
    // 2.7, 2.75, 3.25, each from when the end before freed it: 0.45, 0.05 and 0.5, mean 1/3
    // (the interleaved steps' short and long gaps sum to the group's time).
    tvvr::metrics::run_log log;
    log.frames_written = false;
    auto frame = [](int s, double rs, double re, double dist, double end, double app) {
        tvvr::metrics::frame_record f{s, 0, rs, re, dist, NAN, NAN, end, app, NAN};
        return f;
    };
    log.frames = {frame(0, 0.0, 0.25, 0.25, 2.25, 2.3), frame(1, 0.25, 0.5, 2.25, 2.75, 3.5),
                  frame(2, 0.5, 0.75, 2.25, 2.7, 3.5), frame(3, 0.75, 1.0, 2.75, 3.25, 3.5)};
    const calibration cal = calibrate_pipelined({{1, log}});
    BOOST_TEST(cal.at(1).t_read == 0.25, tt::tolerance(1e-9));
    BOOST_TEST(cal.at(1).t_io == 0.25, tt::tolerance(1e-9));
    BOOST_TEST(cal.at(1).t_or - cal.at(1).t_io == 1.0 / 3, tt::tolerance(1e-9));
}

BOOST_AUTO_TEST_CASE(pipelined_calibration_reads_each_group_of_a_partitioned_run_separately) {
    // L = 2, CPU-bound (render 2 per group, I/O 0.5): the groups' steps interleave in time, and
    // each group's render is recovered from its own steps.
    const step_cost c{0.5, 2.5, 0.5};
    const calibration cal = calibrate_pipelined({{1, simulate_queued(c, 8, 2, 0, 1)}});
    BOOST_TEST(cal.at(1).t_read == 0.5, tt::tolerance(1e-9));
    BOOST_TEST(cal.at(1).t_or - cal.at(1).t_io == 2.0, tt::tolerance(1e-9));
}
