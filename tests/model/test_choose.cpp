// The chosen L is the argmin of the prediction per criterion, ties to the smallest L, and
// the paper's Table 1 costs give the partitionings of its Fig. 5.
#include <boost/test/unit_test.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>

#include "common/divisors.hpp"
#include "common/error.hpp"
#include "model/choose.hpp"
#include "model/equations.hpp"

using namespace tvvr::model;
namespace tt = boost::test_tools;

namespace {

// Table 1 "total time" per group size, plus a t_io that every t_or includes.
calibration table_1(double t_io) {
    calibration cal;
    const std::pair<int, double> total[] = {{32, 4.137}, {16, 7.584}, {8, 13.413},
                                            {4, 26.107}, {2, 49.98},  {1, 76.96}};
    for (auto [p, t] : total) cal.set(p, {t_io, t + t_io, NAN});
    return cal;
}

double value(const prediction& r, criterion c) {
    return c == criterion::overall ? r.overall_s : c == criterion::startup ? r.startup_s : r.interframe_s;
}

}  // namespace

BOOST_AUTO_TEST_CASE(valid_partitions_are_the_divisors_of_p) {
    BOOST_TEST(tvvr::divisors(12) == (std::vector<int>{1, 2, 3, 4, 6, 12}), tt::per_element());
    BOOST_TEST(tvvr::divisors(7) == (std::vector<int>{1, 7}), tt::per_element());
    BOOST_TEST(tvvr::divisors(0).empty());
}

BOOST_AUTO_TEST_CASE(chosen_l_is_the_argmin_for_every_criterion) {
    for (int P : {16, 32})
        for (double t_io : {0.0, 1.0, 3.5, 6.0}) {
            const auto s = predict(table_1(t_io), P, P, 0);
            for (criterion c : {criterion::overall, criterion::startup, criterion::interframe}) {
                const auto& best = choose(s.rows, c);
                // Within the documented tie tolerance: rounding may put L = 1 a hair above L = 2.
                for (const auto& r : s.rows)
                    BOOST_TEST(value(best, c) <= value(r, c) + 1e-9 * std::abs(value(r, c)));
            }
        }
}

BOOST_AUTO_TEST_CASE(ties_go_to_the_smallest_l) {
    const std::vector<prediction> rows = {{1, 8, 10.0, 2.0, 1.0}, {2, 4, 9.0, 3.0, 1.0},
                                          {4, 2, 9.0, 4.0, 1.0}, {8, 1, 9.5, 5.0, 0.5}};
    BOOST_TEST(choose(rows, criterion::overall).L == 2);
    BOOST_TEST(choose(rows, criterion::startup).L == 1);
    BOOST_TEST(choose(rows, criterion::interframe).L == 8);
    const std::vector<prediction> flat = {{1, 4, 5.0, 5.0, 0.0}, {2, 2, 5.0, 5.0, 0.0}, {4, 1, 5.0, 5.0, 0.0}};
    for (criterion c : {criterion::overall, criterion::startup, criterion::interframe})
        BOOST_TEST(choose(flat, c).L == 1);
}

BOOST_AUTO_TEST_CASE(start_up_is_best_with_one_group_for_table_1) {
    // t_or(p) falls with p, so the whole machine on one volume shows the first frame soonest.
    BOOST_TEST(choose(predict(table_1(1.0), 32, 32, 0).rows, criterion::startup).L == 1);
}

BOOST_AUTO_TEST_CASE(table_1_with_t_io_3_5_gives_the_papers_fig_5_partitionings) {
    // docs/model.md: with t_io = 3.5 s the best L is 4 for P = 16 and 8 for P = 32, N = P.
    BOOST_TEST(choose(predict(table_1(3.5), 16, 16, 0).rows, criterion::overall).L == 4);
    const auto s32 = predict(table_1(3.5), 32, 32, 0);
    const auto& best = choose(s32.rows, criterion::overall);
    BOOST_TEST(best.L == 8);
    // By hand (corrected 4.3): L = 8, P_g = 4, t_or = 29.607: 4 * 29.607 + min{26.107, 24.5} = 142.928.
    BOOST_TEST(best.overall_s == 142.928, tt::tolerance(1e-9));
    BOOST_TEST(s32.rows.front().overall_s == 32 * (4.137 + 3.5), tt::tolerance(1e-9));  // (4.1)
}

BOOST_AUTO_TEST_CASE(simulated_and_predicted_sweeps_choose_the_same_l) {
    for (int P : {16, 32})
        for (double t_io : {0.5, 3.5}) {
            const auto a = predict(table_1(t_io), P, 2 * P, 0);
            const auto b = simulate_all(table_1(t_io), P, 2 * P, 0);
            BOOST_TEST(choose(a.rows, criterion::overall).L == choose(b.rows, criterion::overall).L);
        }
}

BOOST_AUTO_TEST_CASE(partitionings_whose_group_size_is_not_calibrated_are_skipped) {
    const auto s = predict(table_1(1.0), 512, 512, 0);  // Table 1 stops at 32 nodes
    BOOST_TEST(s.rows.front().L == 16);
    BOOST_TEST(s.rows.size() == 6u);
    BOOST_TEST(s.skipped == (std::vector<int>{1, 2, 4, 8}), tt::per_element());
}

BOOST_AUTO_TEST_CASE(no_calibrated_partitioning_is_an_error_listing_the_calibration) {
    calibration cal;
    cal.set(3, {1.0, 2.0, NAN});
    try {
        predict(cal, 8, 8, 0);
        BOOST_FAIL("expected an error");
    } catch (const tvvr::error& e) {
        BOOST_TEST(std::string(e.what()).find("calibrated: 3") != std::string::npos);
    }
}

BOOST_AUTO_TEST_CASE(readahead_without_a_t_read_column_is_an_error) {
    BOOST_CHECK_THROW(predict(table_1(1.0), 16, 16, 1), tvvr::error);
}

BOOST_AUTO_TEST_CASE(the_model_choices_give_the_closed_forms_on_the_papers_table_1_calibration) {
    // docs/table1-calibration.csv, the file the docs feed to tvvr model: Table 1 at t_io = 3.5 s.
    const char* src = std::getenv("TVVR_SOURCE_DIR");
    BOOST_TEST_REQUIRE(src != nullptr);
    const calibration cal = read_calibration_csv(std::string(src) + "/docs/table1-calibration.csv");
    for (int P : {16, 32})
        for (int N : {P, 2 * P + 3}) {
            for (bool simulated : {false, true}) {
                const auto paper = sweep_of(model_kind::paper, simulated, cal, P, N, 0, 1);
                const auto tvvr = sweep_of(model_kind::tvvr, simulated, cal, P, N, 0, 1);
                BOOST_TEST(paper.rows.size() == tvvr::divisors(P).size());
                BOOST_TEST(tvvr.rows.size() == paper.rows.size());
                for (std::size_t i = 0; i < paper.rows.size(); ++i) {
                    const int L = paper.rows[i].L;
                    const step_cost& c = cal.at(P / L);
                    BOOST_TEST_CONTEXT("P " << P << " N " << N << " L " << L << " simulated " << simulated) {
                        BOOST_TEST(paper.rows[i].overall_s == overall_no_readahead(N, L, c), tt::tolerance(1e-9));
                        if (N % L == 0) BOOST_TEST(paper.rows[i].overall_s == eq_4_3(N, L, c.t_io, c.t_or), tt::tolerance(1e-9));
                        BOOST_TEST(tvvr.rows[i].overall_s == overall_inbox(N, L, c), tt::tolerance(1e-9));
                        BOOST_TEST(tvvr.rows[i].startup_s == c.t_or, tt::tolerance(1e-9));
                    }
                }
            }
            // (4.1) at L = 1; tvvr's host reads the next step while the group renders: t_io + N t_g.
            const step_cost& whole = cal.at(P);
            BOOST_TEST(sweep_of(model_kind::paper, false, cal, P, N, 0, 1).rows.front().overall_s == eq_4_1(N, whole.t_or),
                       tt::tolerance(1e-9));
            BOOST_TEST(sweep_of(model_kind::tvvr, false, cal, P, N, 0, 1).rows.front().overall_s ==
                           whole.t_io + N * (whole.t_or - whole.t_io),
                       tt::tolerance(1e-9));
        }
    BOOST_TEST(model_name(model_kind::paper) == "paper");
    BOOST_TEST(model_name(model_kind::tvvr) == "tvvr");
}
