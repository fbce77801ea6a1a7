// Each equation against numbers computed by hand, some from the paper's Table 1.
#include <boost/test/unit_test.hpp>

#include "common/error.hpp"
#include "model/equations.hpp"

using namespace tvvr::model;
namespace tt = boost::test_tools;

// Table 1, total time per frame: 32 nodes 4.137 s, 8 nodes 13.413 s, 1 node 76.96 s.
BOOST_AUTO_TEST_CASE(eq_4_1_is_n_times_t_or_of_p_for_table_1_at_32_nodes) {
    BOOST_TEST(eq_4_1(32, 4.137) == 132.384, tt::tolerance(1e-12));
}

BOOST_AUTO_TEST_CASE(eq_4_2_cpu_bound_adds_p_minus_1_reads_for_table_1_at_1_node) {
    // t_or(1) = 76.96 > P t_io = 32 * 0.5 = 16: k = 1, T = 76.96 + 31 * 0.5 = 92.46.
    BOOST_TEST(eq_4_2(32, 32, 0.5, 76.96) == 92.46, tt::tolerance(1e-12));
}

BOOST_AUTO_TEST_CASE(eq_4_2_io_bound_adds_the_last_steps_render_time) {
    // t_or = 10 < P t_io = 4 * 3 = 12, N = 8 (k = 2): T = 2 * 12 + (10 - 3) = 31.
    BOOST_TEST(eq_4_2(8, 4, 3.0, 10.0) == 31.0, tt::tolerance(1e-12));
}

BOOST_AUTO_TEST_CASE(eq_4_3_for_table_1_at_8_nodes_in_4_groups) {
    // P = 32, L = 4, t_or(8) = 13.413, t_io = 2: N/L = 8, max{13.413, 8} = 13.413,
    // min{11.413, 6} = 6: T = 107.304 + 6 = 113.304.
    BOOST_TEST(eq_4_3(32, 4, 2.0, 13.413) == 113.304, tt::tolerance(1e-12));
}

BOOST_AUTO_TEST_CASE(eq_4_3_reduces_to_eq_4_1_at_one_group) {
    BOOST_TEST(eq_4_3(16, 1, 1.5, 7.584) == eq_4_1(16, 7.584), tt::tolerance(1e-12));
}

BOOST_AUTO_TEST_CASE(eq_4_3_at_l_equal_p_is_eq_4_2) {
    BOOST_TEST(eq_4_3(64, 32, 0.7, 76.96) == eq_4_2(64, 32, 0.7, 76.96), tt::tolerance(1e-12));
    BOOST_TEST(eq_4_3(8, 4, 3.0, 10.0) == eq_4_2(8, 4, 3.0, 10.0), tt::tolerance(1e-12));
}

BOOST_AUTO_TEST_CASE(eq_4_3_refuses_n_not_a_multiple_of_l) {
    BOOST_CHECK_THROW(eq_4_3(10, 4, 1.0, 5.0), tvvr::error);
}

BOOST_AUTO_TEST_CASE(exact_form_equals_eq_4_3_when_l_divides_n) {
    for (int L : {1, 2, 4, 8, 16, 32})
        for (double t_io : {0.0, 0.5, 2.0, 5.0}) {
            const step_cost c{t_io, 13.413 + t_io, 0};
            BOOST_TEST(overall_no_readahead(32, L, c) == eq_4_3(32, L, c.t_io, c.t_or), tt::tolerance(1e-12));
        }
}

BOOST_AUTO_TEST_CASE(exact_form_counts_the_partial_last_round_when_l_does_not_divide_n) {
    // N = 10, L = 4, t_io = 1, t_or = 6 (cpu bound): steps start 0,1,2,3, 6,7,8,9, 12,13;
    // the last appears at 13 + 6 = 19.
    BOOST_TEST(overall_no_readahead(10, 4, {1.0, 6.0, 0}) == 19.0, tt::tolerance(1e-12));
}

BOOST_AUTO_TEST_CASE(unbounded_readahead_without_a_disk_part_is_the_paper_model) {
    const step_cost c{1.5, 9.0, 0.0};
    BOOST_TEST(overall_readahead_unbounded(12, 3, c) == overall_no_readahead(12, 3, c), tt::tolerance(1e-12));
}

BOOST_AUTO_TEST_CASE(unbounded_readahead_hides_the_disk_behind_rendering) {
    // t_read = t_io = 1 (no distribution), t_or = 4, L = 1, N = 3: the disk reads steps at
    // 0-1, 1-2, 2-3; the group renders 3 s each from 1: frames at 4, 7, 10.
    BOOST_TEST(overall_readahead_unbounded(3, 1, {1.0, 4.0, 1.0}) == 10.0, tt::tolerance(1e-12));
    BOOST_TEST(overall_no_readahead(3, 1, {1.0, 4.0, 1.0}) == 12.0, tt::tolerance(1e-12));
}

BOOST_AUTO_TEST_CASE(interframe_divides_by_n_minus_1_and_is_zero_for_one_frame) {
    BOOST_TEST(interframe(5, 12.0, 4.0) == 2.0, tt::tolerance(1e-12));
    BOOST_TEST(interframe(1, 4.0, 4.0) == 0.0);
    BOOST_TEST(startup({1.0, 4.0, 0.5}) == 4.0);
}
