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
