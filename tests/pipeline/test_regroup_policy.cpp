// -L auto's regroup policy on its own: its states and the L it gives each frame, driven by frame
// records made up here (no pipeline runs), whose costs make the right L obvious.
#include <boost/test/unit_test.hpp>

#include <chrono>
#include <limits>
#include <vector>

#include "fixture.hpp"
#include "model/calibration_cache.hpp"
#include "pipeline/auto_run.hpp"

using namespace tvvr;
using namespace tvvr::testing;
using state = pipeline::regroup_policy::state;

namespace {

// A series of `steps` small steps and the -L auto plan of P = 4 over it (L 1, 2 or 4).
struct policy_fixture {
    temp_dir dir;
    series s;
    pipeline::run_plan plan;
    explicit policy_fixture(int steps, bool cache) {
        write_synth_series(dir.path() / "s", {8, 8, 8}, scalar_type::f32, steps);
        s = open_series({(dir.path() / "s").string()});
        auto o = small_options(4, 0);
        o.view.range = value_range{0, 1};
        if (cache) o.flow.regroup.cache = dir.path() / "cache";
        plan = pipeline::make_plan(s, o);
    }
};

// Makes the records a run would have measured: the host reads each step in t_read, one after
// another, and sends it at once; the frame's group (position mod L) works t_g on it once it is
// free. Every frame's costs are exactly these, so calibrate_pipelined reads them back.
struct fake_run {
    double host = 0;             // when the host's next read starts
    std::vector<double> free_at = std::vector<double>(8, 0.0);  // by group, when it is free
    metrics::frame_record frame(int position, int L, double t_read, double t_g) {
        metrics::frame_record r;
        r.frame = r.step = position;
        r.partitions = L;
        r.group = position % L;
        r.read_start = host;
        r.read_end = r.distributed = host + t_read;
        host = r.read_end;
        double& free = free_at[static_cast<std::size_t>(r.group)];
        const double start = std::max(r.distributed, free);
        r.init_end = r.raycast_end = r.composite_end = r.assembled = start + t_g;
        r.written = std::numeric_limits<double>::quiet_NaN();  // small_options: no output, frames appear when assembled
        free = r.assembled;
        return r;
    }
};

// The cache of a slow disk: 1 s a read, and a group's work of 0.3 s plus 0.8 s shared among its
// nodes (0.5 s for a group of 4, 0.7 s of 2, 1.1 s of 1). Every L then renders at the disk's
// pace, and one group of four drains soonest: L = 1. Were reads free, four groups of one would
// render 0.275 s a frame against one group's 0.5 s: L = 4.
void store_slow_disk_calibration(policy_fixture& fx) {
    model::cached_calibration known;
    known.cal.set(4, {1.0, 1.5, 1.0});
    known.cal.set(2, {1.0, 1.7, 1.0});
    known.cal.set(1, {1.0, 2.1, 1.0});
    known.written = std::chrono::duration_cast<std::chrono::seconds>(std::chrono::system_clock::now().time_since_epoch()).count();
    model::store_cached(fx.plan.flow.regroup.cache, pipeline::cache_key_of(fx.plan), known);
}

}  // namespace

BOOST_AUTO_TEST_SUITE(regroup_policy)

BOOST_AUTO_TEST_CASE(without_a_cache_it_calibrates_each_L_most_groups_first_then_settles_on_the_most_groups_when_work_does_not_shrink) {
    policy_fixture fx(48, false);
    pipeline::regroup_policy pol(fx.plan);
    BOOST_TEST((pol.current() == state::calibrating));
    // 48 frames, L in {1, 2, 4}: k = clamp(48 / (3 * 7), 2, 4) = 2 frames per group: 8 at L 4,
    // 4 at L 2, 2 at L 1.
    BOOST_TEST(pol.calibration_end() == 14);
    BOOST_TEST(pol.first_L() == 4);
    std::vector<int> Ls;
    for (int f = 0; f < 14; ++f) Ls.push_back(pol.L_of(f));
    const std::vector<int> expect = {4, 4, 4, 4, 4, 4, 4, 4, 2, 2, 2, 2, 1, 1};
    BOOST_TEST(Ls == expect, boost::test_tools::per_element());
    BOOST_TEST((pol.current() == state::awaiting_calibration));
    // A group's work that does not shrink with its size (0.1 s whatever the group) and reads
    // that cost nothing: four groups of one finish the run four times sooner than one of four.
    fake_run run;
    for (int f = 0; f < 14; ++f) {
        (void)pol.step(run.frame(f, Ls[static_cast<std::size_t>(f)], 0.001, 0.1));
        // Until the last calibration frame has appeared, nothing is chosen.
        if (f < 13) BOOST_TEST((pol.current() == state::awaiting_calibration), "after frame " << f);
    }
    BOOST_TEST((pol.current() == state::settled));
    BOOST_TEST(pol.L_of(14) == 4);
    const auto& rep = pol.report();
    BOOST_TEST(rep.calibration_frames == 14);
    BOOST_TEST(rep.initial_L == 4);
    BOOST_TEST_REQUIRE(rep.changes.size() == 1u);  // from the calibration's last L (1) to its choice
    BOOST_TEST(rep.changes[0].from == 1);
    BOOST_TEST(rep.changes[0].to == 4);
    BOOST_TEST(rep.changes[0].after_frames == 14);
}

BOOST_AUTO_TEST_CASE(a_cached_calibration_chooses_before_the_first_frame_and_a_better_L_is_taken_only_at_the_second_check_in_a_row) {
    policy_fixture fx(96, true);
    store_slow_disk_calibration(fx);

    pipeline::regroup_policy pol(fx.plan);
    BOOST_TEST((pol.current() == state::settled));
    BOOST_TEST((pol.report().cache == model::cache_status::used));
    BOOST_TEST(pol.calibration_end() == 0);
    BOOST_TEST(pol.first_L() == 1);
    BOOST_TEST(pol.checks_interval() == 32);  // max(8 L_max, 96 / 6)

    // The run finds the disk fast (1 ms a read) and the work as the cache had it: four groups
    // are predicted almost twice as fast. Frames appear 4 behind.
    fake_run run;
    std::vector<int> Ls;
    std::vector<state> states;
    for (int f = 0; f < 96; ++f) {
        Ls.push_back(pol.L_of(f));
        if (f >= 4) {
            const int a = f - 4;
            (void)pol.step(run.frame(a, Ls[static_cast<std::size_t>(a)], 0.001, 0.5));
        }
        states.push_back(pol.current());
    }
    const auto& rep = pol.report();
    BOOST_TEST_REQUIRE(rep.changes.size() == 1u);
    const pipeline::partition_change& c = rep.changes[0];
    BOOST_TEST(c.from == 1);
    BOOST_TEST(c.to == 4);
    // The first check (once 32 frames are distributed) only notes it; the second, 32 frames
    // later, moves the frames from there on.
    BOOST_TEST(c.after_frames == 64);
    BOOST_TEST((states[40] == state::confirming));
    BOOST_TEST((states[70] == state::settled));
    for (int f = 0; f < 96; ++f)
        BOOST_TEST(Ls[static_cast<std::size_t>(f)] == (f < c.after_frames ? 1 : 4), "frame " << f);
}

BOOST_AUTO_TEST_CASE(a_check_that_does_not_agree_with_the_last_one_goes_back_to_settled_and_l_stays) {
    policy_fixture fx(96, true);
    store_slow_disk_calibration(fx);
    pipeline::regroup_policy pol(fx.plan);
    BOOST_TEST(pol.first_L() == 1);
    // The first stretch finds the disk fast ("four groups"), the next slow again, as the cache
    // had it: no move.
    fake_run run;
    std::vector<int> Ls;
    bool confirmed_once = false;
    for (int f = 0; f < 96; ++f) {
        Ls.push_back(pol.L_of(f));
        if (f >= 4) {
            const int a = f - 4;
            const bool heavy = a < 32;  // fast reads: compute-bound
            (void)pol.step(run.frame(a, Ls[static_cast<std::size_t>(a)], heavy ? 0.001 : 1.0, 0.5));
        }
        confirmed_once = confirmed_once || pol.current() == state::confirming;
    }
    BOOST_TEST(confirmed_once);
    BOOST_TEST((pol.current() == state::settled));
    BOOST_TEST(pol.report().changes.empty());
    for (int L : Ls) BOOST_TEST(L == 1);
}

BOOST_AUTO_TEST_SUITE_END()
