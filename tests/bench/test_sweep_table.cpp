// Sweep rows grouped into medians and spreads per configuration, against hand-computed values,
// and the run CSV read back field for field.
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <unistd.h>

#include "bench_common.hpp"

using namespace tvvr::bench;
namespace tt = boost::test_tools;

namespace {

sweep_run run(int P, int L, int rep, double overall, double predicted, bool automatic = false, double calibration = 0) {
    sweep_run r;
    r.key.P = P;
    r.key.L = L;
    r.key.automatic = automatic;
    r.group_size = P / L;
    r.repeat = rep;
    r.frames = 8;
    r.overall_s = overall;
    r.startup_s = overall / 8;
    r.pred_overall_s = predicted;
    r.calibration_s = calibration;
    r.dataset = "a,b";  // a comma: the CSV must quote it
    r.init_s = NAN;     // a figure a run did not measure is left out of the median
    return r;
}

}  // namespace

BOOST_AUTO_TEST_CASE(repeats_of_one_configuration_become_one_row_with_median_min_and_max) {
    const std::vector<sweep_run> runs = {run(2, 1, 0, 3.0, 3.3), run(2, 2, 0, 2.0, 2.1), run(2, 1, 1, 5.0, 3.3),
                                         run(2, 2, 1, 2.4, 2.1), run(2, 1, 2, 4.0, 3.3), run(2, 2, 2, 2.2, 2.1)};
    const auto rows = summarize_sweep(runs);
    BOOST_TEST_REQUIRE(rows.size() == 2u);
    BOOST_TEST(rows[0].key.L == 1);  // key order: L increasing
    BOOST_TEST(rows[0].n == 3);
    BOOST_TEST(rows[0].overall.median == 4.0);
    BOOST_TEST(rows[0].overall.min == 3.0);
    BOOST_TEST(rows[0].overall.max == 5.0);
    BOOST_TEST(rows[0].pred_error() == 3.3 / 4.0 - 1, tt::tolerance(1e-12));
    BOOST_TEST(rows[1].overall.median == 2.2);
    BOOST_TEST(rows[1].overall.spread() == 0.4, tt::tolerance(1e-12));
    BOOST_TEST(rows[1].init.n == 0);  // every init was NaN
}

BOOST_AUTO_TEST_CASE(an_even_number_of_repeats_takes_the_mean_of_the_middle_two) {
    const auto rows = summarize_sweep({run(1, 1, 0, 1.0, 1), run(1, 1, 1, 4.0, 1), run(1, 1, 2, 2.0, 1), run(1, 1, 3, 3.0, 1)});
    BOOST_TEST_REQUIRE(rows.size() == 1u);
    BOOST_TEST(rows[0].overall.median == 2.5);
}

BOOST_AUTO_TEST_CASE(automatic_rows_count_their_calibration_and_the_best_fixed_l_ignores_them) {
    const std::vector<sweep_run> runs = {run(4, 1, 0, 6.0, 6), run(4, 2, 0, 4.0, 4), run(4, 4, 0, 5.0, 5),
                                         run(4, 2, 0, 3.0, 4, true, 0.5), run(4, 2, 1, 3.4, 4, true, 0.7)};
    const auto rows = summarize_sweep(runs);
    BOOST_TEST_REQUIRE(rows.size() == 4u);
    const sweep_summary* autos = nullptr;
    for (const auto& r : rows)
        if (r.key.automatic) autos = &r;
    BOOST_TEST_REQUIRE(autos != nullptr);
    BOOST_TEST(autos->overall_with_calibration.median == 0.5 * ((3.0 + 0.5) + (3.4 + 0.7)), tt::tolerance(1e-12));
    const sweep_summary* best = best_fixed(rows, autos->key);
    BOOST_TEST_REQUIRE(best != nullptr);
    BOOST_TEST(best->key.L == 2);
    BOOST_TEST(!best->key.automatic);
    BOOST_TEST(best->overall.median == 4.0);
}

BOOST_AUTO_TEST_CASE(the_run_csv_reads_back_what_was_written) {
    const std::string path =
        (std::filesystem::temp_directory_path() / ("tvvr_sweep_" + std::to_string(getpid()) + ".csv")).string();
    std::remove(path.c_str());
    std::vector<sweep_run> runs = {run(2, 1, 0, 3.25, 3.5), run(2, 2, 1, 2.125, 2.0, true, 0.25)};
    runs[1].key.distribution = "slices";
    runs[1].key.bandwidth_mbps = 12.5;
    runs[1].key.K = 2;
    {
        csv_writer w(path, sweep_run_header());
        for (const auto& r : runs) w.row(sweep_run_fields(r));
    }
    const auto back = read_sweep_runs(path);
    std::remove(path.c_str());
    BOOST_TEST_REQUIRE(back.size() == 2u);
    for (std::size_t i = 0; i < 2; ++i) {
        BOOST_TEST((back[i].key == runs[i].key));
        BOOST_TEST(back[i].repeat == runs[i].repeat);
        BOOST_TEST(back[i].overall_s == runs[i].overall_s);
        BOOST_TEST(back[i].pred_overall_s == runs[i].pred_overall_s);
        BOOST_TEST(back[i].calibration_s == runs[i].calibration_s);
        BOOST_TEST(back[i].dataset == "a,b");
        BOOST_TEST(std::isnan(back[i].init_s));
    }
}
