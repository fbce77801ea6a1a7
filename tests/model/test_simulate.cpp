// The simulator against the closed forms where they hold, and against hand-drawn timelines
// where they do not.
#include <boost/test/unit_test.hpp>

#include <algorithm>
#include <vector>

#include "common/error.hpp"
#include "metrics/metrics.hpp"
#include "model/equations.hpp"
#include "model/simulate.hpp"

using namespace tvvr::model;
namespace tt = boost::test_tools;

namespace {
double simulated_overall(const step_cost& c, int N, int L, int K) {
    return tvvr::metrics::derive(simulate(c, N, L, K)).overall_s;
}
}  // namespace

BOOST_AUTO_TEST_CASE(simulator_agrees_with_eq_4_3_within_1_percent_for_p_16_to_512) {
    for (int P : {16, 32, 64, 512})
        for (int L = 1; L <= P; L *= 2)
            for (double t_io : {0.1, 1.0, 3.0, 20.0}) {
                const double t_or = 4.0 + 64.0 / (P / L) + t_io;  // any t_or >= t_io
                const step_cost c{t_io, t_or, 0.5 * t_io};
                const double closed = eq_4_3(P, L, c.t_io, c.t_or);
                BOOST_TEST_CONTEXT("P " << P << " L " << L << " t_io " << t_io)
                BOOST_TEST(simulated_overall(c, P, L, 0) == closed, tt::tolerance(0.01));
            }
}

BOOST_AUTO_TEST_CASE(simulator_agrees_with_the_exact_form_when_l_does_not_divide_n) {
    for (int N : {1, 5, 10, 33})
        for (int L : {1, 3, 4, 7}) {
            const step_cost c{1.0, 6.0, 0.4};
            BOOST_TEST_CONTEXT("N " << N << " L " << L)
            BOOST_TEST(simulated_overall(c, N, L, 0) == overall_no_readahead(N, L, c), tt::tolerance(1e-9));
        }
}

BOOST_AUTO_TEST_CASE(simulator_with_ample_buffers_reaches_the_unbounded_readahead_form) {
    for (int L : {1, 2, 4, 8})
        for (double t_read : {0.2, 1.0, 2.0}) {
            const step_cost c{2.0, 2.0 + 16.0 / (8 / L), t_read};
            BOOST_TEST_CONTEXT("L " << L << " t_read " << t_read)
            BOOST_TEST(simulated_overall(c, 32, L, 32) == overall_readahead_unbounded(32, L, c),
                       tt::tolerance(0.01));
        }
}

BOOST_AUTO_TEST_CASE(one_readahead_buffer_overlaps_the_read_with_the_previous_render) {
    // L = 1, t_read = 1, distribution 0.5, render 2 (t_io 1.5, t_or 3.5), K = 1, N = 3.
    // Step 0: read 0-1, distribute 1-1.5, appears 3.5. Step 1: the buffer frees at 1.5, read
    // 1.5-2.5, waits for the group until 3.5, distributed 4, appears 6. Step 2: read 4-5,
    // distributed 6.5, appears 8.5. Without read-ahead: 3 x 3.5 = 10.5.
    const step_cost c{1.5, 3.5, 1.0};
    const auto log = simulate(c, 3, 1, 1);
    BOOST_TEST(log.frames[1].read_start == 1.5, tt::tolerance(1e-12));
    BOOST_TEST(log.frames[1].distributed == 4.0, tt::tolerance(1e-12));
    BOOST_TEST(log.frames[2].read_start == 4.0, tt::tolerance(1e-12));
    BOOST_TEST(simulated_overall(c, 3, 1, 1) == 8.5, tt::tolerance(1e-12));
    BOOST_TEST(simulated_overall(c, 3, 1, 0) == 10.5, tt::tolerance(1e-12));
}

BOOST_AUTO_TEST_CASE(simulated_frames_appear_t_or_after_their_read_starts_without_readahead) {
    const step_cost c{0.5, 3.0, 0.25};
    const auto log = simulate(c, 12, 3, 0);
    BOOST_TEST(log.frames.size() == 12u);
    for (const auto& f : log.frames) {
        BOOST_TEST(f.written - f.read_start == 3.0, tt::tolerance(1e-9));
        BOOST_TEST(f.distributed - f.read_start == 0.5, tt::tolerance(1e-9));
        BOOST_TEST(f.group == f.step % 3);
    }
    BOOST_TEST(tvvr::metrics::derive(log).startup_latency_s == 3.0, tt::tolerance(1e-12));
}

BOOST_AUTO_TEST_CASE(the_disk_never_reads_two_steps_at_once) {
    const step_cost c{1.0, 5.0, 0.75};
    for (int K : {0, 1, 2, 8}) {
        const auto log = simulate(c, 20, 4, K);
        for (std::size_t i = 1; i < log.frames.size(); ++i)
            BOOST_TEST(log.frames[i].read_start >= log.frames[i - 1].read_end - 1e-12);
    }
}

namespace {
double queued_overall(const step_cost& c, int N, int L, int K, int queue) {
    return tvvr::metrics::derive(simulate_queued(c, N, L, K, queue)).overall_s;
}
}  // namespace

BOOST_AUTO_TEST_CASE(a_queued_group_overlaps_the_next_read_with_its_render_at_l_1) {
    // L = 1, t_io = t_read = 1, render 2 (t_or 3), queue 1, K = 0, N = 4, drawn by hand:
    // step 0: read 0-1, distributed 1, renders 1-3. Step 1: read 1-2, the inbox is free (step 0
    // started at 1), distributed 2, renders 3-5. Step 2: read 2-3, admitted when step 1 starts
    // (3), renders 5-7. Step 3: read 3-4, admitted at 5, renders 7-9. T = t_io + N t_g = 9,
    // where the paper's machine takes N t_or = 12.
    const step_cost c{1.0, 3.0, 1.0};
    const auto log = simulate_queued(c, 4, 1, 0, 1);
    BOOST_TEST(log.frames[1].distributed == 3.0, tt::tolerance(1e-12));  // the group takes it at 3
    BOOST_TEST(log.frames[2].read_start == 2.0, tt::tolerance(1e-12));   // the host sent step 1 at 2
    BOOST_TEST(log.frames[3].read_start == 3.0, tt::tolerance(1e-12));   // and step 2 at 3
    BOOST_TEST(log.frames[3].distributed == 7.0, tt::tolerance(1e-12));
    BOOST_TEST(queued_overall(c, 4, 1, 0, 1) == 9.0, tt::tolerance(1e-12));
    BOOST_TEST(simulated_overall(c, 4, 1, 0) == 12.0, tt::tolerance(1e-12));
}

BOOST_AUTO_TEST_CASE(a_queued_pipeline_bound_by_io_ends_one_render_after_the_last_read) {
    // t_io 2 > render 1: the host never waits, T = N t_io + t_g for every L.
    const step_cost c{2.0, 3.0, 2.0};
    for (int L : {1, 2, 4})
        for (int queue : {1, 2}) {
            BOOST_TEST_CONTEXT("L " << L << " queue " << queue)
            BOOST_TEST(queued_overall(c, 8, L, 0, queue) == 8 * 2.0 + 1.0, tt::tolerance(1e-12));
        }
}

BOOST_AUTO_TEST_CASE(an_unbounded_queue_reaches_the_unbounded_readahead_form_with_all_io_on_the_disk) {
    // With inboxes that never fill, the host is a chain of t_io per step and a group starts a
    // step when it has arrived and its previous one appeared: the read-ahead form with
    // t_read = t_io and no distribution cost.
    for (int L : {1, 2, 4, 8})
        for (double t_io : {0.2, 1.0, 2.0, 5.0}) {
            const step_cost c{t_io, t_io + 16.0 / (8 / L), 0.5 * t_io};
            const step_cost all_read{c.t_io, c.t_or, c.t_io};
            BOOST_TEST_CONTEXT("L " << L << " t_io " << t_io)
            BOOST_TEST(queued_overall(c, 32, L, 0, 32) == overall_readahead_unbounded(32, L, all_read),
                       tt::tolerance(1e-9));
        }
}

BOOST_AUTO_TEST_CASE(a_queue_of_nothing_waits_for_the_previous_step_to_appear) {
    // queue 0: step 1 of L = 1 is distributed only when step 0 has appeared (3), though its
    // read ended at 2; T = 3 + 2 + 2 = 7 for N = 3.
    const step_cost c{1.0, 3.0, 1.0};
    const auto log = simulate_queued(c, 3, 1, 0, 0);
    BOOST_TEST(log.frames[1].distributed == 3.0, tt::tolerance(1e-12));
    BOOST_TEST(queued_overall(c, 3, 1, 0, 0) == 7.0, tt::tolerance(1e-12));
}

BOOST_AUTO_TEST_CASE(queued_readahead_reads_no_earlier_than_k_steps_ahead_and_one_at_a_time) {
    const step_cost c{1.0, 5.0, 0.75};
    for (int K : {0, 1, 2, 8})
        for (int queue : {0, 1, 2}) {
            const auto log = simulate_queued(c, 20, 2, K, queue);
            for (std::size_t i = 1; i < log.frames.size(); ++i) {
                BOOST_TEST(log.frames[i].read_start >= log.frames[i - 1].read_end - 1e-12);
                if (i >= static_cast<std::size_t>(K + 1))  // asked for step i - K: step i - K - 1 was read
                    BOOST_TEST(log.frames[i].read_start >= log.frames[i - K - 1].read_end - 1e-12);
            }
            BOOST_TEST(tvvr::metrics::derive(log).startup_latency_s == c.t_or, tt::tolerance(1e-12));
        }
    BOOST_CHECK_THROW(simulate_queued(c, 4, 1, 0, -1), tvvr::error);
}

BOOST_AUTO_TEST_CASE(the_inbox_closed_form_equals_the_queued_simulator_without_distribution_cost) {
    // Both regimes and the boundary between them, N a multiple of L or not.
    for (int L : {1, 2, 3, 4, 8})
        for (int N : {1, 2, 7, 16, 33})
            for (double t_io : {0.1, 0.5, 1.0, 2.0, 4.0}) {
                const step_cost c{t_io, t_io + 2.0, t_io};
                BOOST_TEST_CONTEXT("L " << L << " N " << N << " t_io " << t_io)
                BOOST_TEST(queued_overall(c, N, L, 0, 1) == overall_inbox(N, L, c), tt::tolerance(1e-12));
            }
}

// Frames against steps (docs/model.md, "Frames and steps"): T(L) with N_steps reads and N_frames renders.
BOOST_AUTO_TEST_CASE(a_timeline_reads_each_step_once_however_many_frames_show_it) {
    const std::vector<int> one = timeline_reads(16, 0, true);
    BOOST_TEST(one.size() == 16u);
    BOOST_TEST(std::count(one.begin(), one.end(), 1) == 16);
    for (bool linear : {true, false}) {
        const std::vector<int> r = timeline_reads(16, 64, linear);
        BOOST_TEST(r.size() == 64u);
        int sum = 0;
        for (int x : r) sum += x;
        BOOST_TEST(sum == 16);  // every step once
        BOOST_TEST(r.front() == 1);
    }
    // Linear reads a step at the first frame past the one before it; nearest at the first frame closer to it.
    const std::vector<int> lin = timeline_reads(4, 7, true), near = timeline_reads(4, 7, false);
    BOOST_TEST((lin == std::vector<int>{1, 1, 0, 1, 0, 1, 0}));
    BOOST_TEST((near == std::vector<int>{1, 1, 0, 1, 0, 1, 0}));  // frame 1 at 0.5 goes to step 1
    const std::vector<int> still = timeline_reads(1, 120, true);
    BOOST_TEST(still.front() == 1);
    BOOST_TEST(std::count(still.begin(), still.end(), 0) == 119);
}

BOOST_AUTO_TEST_CASE(frames_that_are_steps_simulate_as_before_and_an_io_bound_timeline_pays_its_steps_reads_only) {
    const step_cost c{1.0, 1.01, 1.0};  // t_io = t_read = 1 s, distribution free, t_g = 0.01 s
    for (int L : {1, 2})
        for (int K : {0, 1, 3}) {
            const auto a = simulate_queued(c, 12, L, K, 1), b = simulate_queued(c, std::vector<int>(12, 1), L, K, 1);
            BOOST_TEST(tvvr::metrics::derive(a).overall_s == tvvr::metrics::derive(b).overall_s);
            const auto pa = simulate(c, 12, L, K), pb = simulate(c, std::vector<int>(12, 1), L, K);
            BOOST_TEST(tvvr::metrics::derive(pa).overall_s == tvvr::metrics::derive(pb).overall_s);
        }
    // 16 steps as 64 frames, L = 1, K = 1: the disk reads the 16 steps back to back (each may
    // start once the one before was asked for), frame 59 is the first to need step 15 and
    // appears at 16 + 0.01; frames 60..63 follow it 0.01 apart. 64 steps need 64 reads.
    const auto log = simulate_queued(c, timeline_reads(16, 64, true), 1, 1, 1);
    const auto d = tvvr::metrics::derive(log);
    BOOST_TEST(d.overall_s == 16.05, tt::tolerance(1e-9));
    BOOST_TEST(log.host_io_busy == 16.0, tt::tolerance(1e-12));
    BOOST_TEST(tvvr::metrics::derive(simulate_queued(c, 64, 1, 1, 1)).overall_s >= 64.0);
    // The paper's machine too: a frame whose steps are held costs its group work only.
    BOOST_TEST(tvvr::metrics::derive(simulate(c, timeline_reads(16, 64, true), 1, 0)).overall_s < 16.0 + 64 * 0.01 + 1e-9);
}
