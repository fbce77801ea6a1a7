// The value range: a burst in the middle steps of a series is not clipped by default (a scan of
// every step), and voxels outside an explicit range are counted per frame.
#include <boost/test/unit_test.hpp>

#include <cmath>

#include "common/error.hpp"
#include "fixture.hpp"
#include "pipeline/range.hpp"
#include "volume/nrrd.hpp"

using namespace tvvr;
using namespace tvvr::testing;
namespace utf = boost::unit_test;

namespace {

// Five 8^3 float steps in [0, 1], with a burst up to 10 in 20 voxels of step 2. No min/max in
// the headers, so the range is a scan.
series burst_series(const temp_dir& dir) {
    const dims3 d{8, 8, 8};
    for (int s = 0; s < 5; ++s) {
        std::vector<float> v(512);
        for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<float>((i * 7 + s) % 100) / 99.0f;
        if (s == 2)
            for (std::size_t i = 100; i < 120; ++i) v[i] = 10.0f;
        write_nrrd(dir.path() / ("step_" + std::to_string(s) + ".nrrd"), d, scalar_type::f32,
                   std::as_bytes(std::span(v)));
    }
    return open_series({dir.path().string()});
}

}  // namespace

BOOST_AUTO_TEST_CASE(a_burst_in_the_middle_steps_sets_the_range_and_nothing_is_clipped, *utf::timeout(60)) {
    temp_dir dir;
    const series s = burst_series(dir);
    const auto c = run_capturing(s, small_options(2, 1));
    BOOST_TEST((c.result.range.source == pipeline::range_source::scan));
    BOOST_TEST(c.result.range.scanned.size() == 5u);
    BOOST_TEST(c.result.range.range.hi == 10.0);
    BOOST_TEST_REQUIRE(c.result.log.frames.size() == 5u);
    for (const auto& f : c.result.log.frames) BOOST_TEST(f.clipped == 0.0, "step " << f.step);
}

BOOST_AUTO_TEST_CASE(voxels_outside_an_explicit_range_are_counted_per_frame, *utf::timeout(60)) {
    temp_dir dir;
    const series s = burst_series(dir);
    auto o = small_options(2, 1);
    o.view.range = value_range{0.0, 1.0};
    const auto c = run_capturing(s, o);
    BOOST_TEST((c.result.range.source == pipeline::range_source::option));
    BOOST_TEST_REQUIRE(c.result.log.frames.size() == 5u);
    for (const auto& f : c.result.log.frames) BOOST_TEST(f.clipped == (f.step == 2 ? 20.0 : 0.0), "step " << f.step);
}

BOOST_AUTO_TEST_CASE(the_range_comes_from_the_option_else_the_headers_else_a_scan_of_every_step, *utf::timeout(60)) {
    temp_dir dir;
    const series s = burst_series(dir);
    BOOST_TEST(!s.header_range.has_value());
    const auto r = pipeline::resolve_range(s, {});
    BOOST_TEST((r.source == pipeline::range_source::scan));
    BOOST_TEST(r.scanned == (std::vector<int>{0, 1, 2, 3, 4}));
    value_range expect{1e9, -1e9};
    for (int i = 0; i < s.size(); ++i) {
        const auto v = scan_range(read_step(s, i), s.type);  // the blocking reader as the oracle
        expect.lo = std::min(expect.lo, v.lo);
        expect.hi = std::max(expect.hi, v.hi);
    }
    BOOST_TEST(r.range.lo == expect.lo);
    BOOST_TEST(r.range.hi == expect.hi);
    BOOST_TEST(r.steps.empty());  // one range for the series
    const auto o = pipeline::resolve_range(s, {.option = value_range{-2, 7}});
    BOOST_TEST((o.source == pipeline::range_source::option));
    BOOST_TEST(o.range.hi == 7.0);

    temp_dir synth;
    write_synth_series(synth.path(), {8, 8, 8}, scalar_type::f32, 3);
    const auto h = pipeline::resolve_range(open_series({synth.path().string()}), {});
    BOOST_TEST((h.source == pipeline::range_source::header));
    BOOST_TEST(h.range.hi > 0.5);
}

BOOST_AUTO_TEST_CASE(every_check_of_the_range_is_make_plans, *utf::timeout(60)) {
    temp_dir dir;
    const series s = burst_series(dir);
    auto what = [&](pipeline::options o) {
        try {
            (void)pipeline::make_plan(s, o);
        } catch (const tvvr::error& e) {
            return std::string(e.what());
        }
        return std::string("(no error)");
    };
    auto o = small_options(1, 1);
    o.view.range = value_range{5.0, 1.0};
    BOOST_TEST(what(o) == "--range: expected lo,hi with lo < hi, got '5,1'");
    o.view.range = value_range{0.0, INFINITY};
    BOOST_TEST(what(o).find("--range: lo and hi must be finite") == 0u, what(o));
    o.view.range = value_range{0.0, 1.0};
    o.view.range_scope = pipeline::range_mode::per_step;
    BOOST_TEST(what(o) == "--range: per-step or lo,hi, not both");
    o.view.range.reset();
    o.view.transfer_function.placement = render::tf_placement::preset_range;
    BOOST_TEST(what(o).find("--range per-step cannot go with --tf-range preset") == 0u, what(o));
}

BOOST_AUTO_TEST_CASE(with_per_step_each_frame_is_normalised_by_its_own_steps_min_and_max, *utf::timeout(60)) {
    temp_dir dir;
    const series s = burst_series(dir);
    auto o = small_options(4, 2);
    o.view.range_scope = pipeline::range_mode::per_step;
    const auto c = run_capturing(s, o);
    BOOST_TEST((c.result.range.mode == pipeline::range_mode::per_step));
    BOOST_TEST_REQUIRE(c.result.log.frames.size() == 5u);
    for (const auto& f : c.result.log.frames) {
        const value_range own = scan_range(read_step(s, f.step), s.type);
        BOOST_TEST(f.range_per_step);
        BOOST_TEST(f.range_lo == own.lo, "step " << f.step);
        BOOST_TEST(f.range_hi == own.hi, "step " << f.step);
        BOOST_TEST(f.clipped == 0.0, "step " << f.step);
        // The reference: one brick, the step's own range.
        auto ref_o = o;
        ref_o.view.range = own;
        const float diff = max_difference(c.frames.at(f.step), reference_frame(s, f.step, ref_o));
        BOOST_TEST(diff <= 1e-5f, "step " << f.step << " differs by " << diff);
    }
    // Step 2's burst does not darken the others: their ranges end near 1, not at 10.
    BOOST_TEST(c.result.range.steps[1].hi == 1.0);
    BOOST_TEST(c.result.range.steps[2].hi == 10.0);
    BOOST_TEST(c.result.range.range.hi == 10.0);  // the union, for the summary
}

BOOST_AUTO_TEST_CASE(the_scan_keeps_only_the_steps_the_runs_read_ahead_holds_whatever_the_series_length, *utf::timeout(60)) {
    temp_dir dir;
    const series s = burst_series(dir);
    for (const int K : {0, 1, 3}) {
        BOOST_TEST_CONTEXT("--readahead " << K) {
            auto o = small_options(2, 1);
            o.io.readahead = K;
            const pipeline::run_plan plan = pipeline::make_plan(s, o);
            BOOST_TEST(plan.io.pool_steps == K + 2);  // the scan does not grow the pool
            BOOST_TEST(plan.range.scanned.size() == 5u);
            BOOST_TEST(plan.range.kept == K);  // the pool less the two buffers that cycle
            BOOST_TEST_REQUIRE(plan.io.kept != nullptr);
            BOOST_TEST(plan.io.kept->by_step.size() == static_cast<std::size_t>(K));
            for (int i = 0; i < K; ++i) BOOST_TEST(plan.io.kept->by_step.count(i) == 1u, "step " << i);
            // Kept and handed-on buffers together: at most the run's pool.
            BOOST_TEST(plan.io.kept->by_step.size() + plan.io.kept->pool.size() <= static_cast<std::size_t>(plan.io.pool_steps));
            captured c;
            pipeline::run_hooks hooks;
            hooks.on_image = [&c](int step, const tvvr::image& img) { c.frames.emplace(step, img); };
            const pipeline::result r = pipeline::animate(plan, {}, hooks);
            BOOST_TEST(r.log.frames.size() == 5u);
            BOOST_TEST(plan.io.kept->by_step.empty());  // taken by the run
            BOOST_TEST(plan.io.kept->pool.empty());
            for (const auto& [step, img] : c.frames) {
                auto ref_o = o;
                ref_o.view.range = plan.range.range;
                const float diff = max_difference(img, reference_frame(s, step, ref_o));
                BOOST_TEST(diff <= 1e-5f, "step " << step << " differs by " << diff);
            }
        }
    }
}

BOOST_AUTO_TEST_CASE(the_kept_steps_are_not_read_again, *utf::timeout(60)) {
    temp_dir dir;
    const series s = burst_series(dir);
    auto o = small_options(2, 1);
    o.io.readahead = 2;
    const pipeline::run_plan plan = pipeline::make_plan(s, o);
    BOOST_TEST_REQUIRE(plan.range.kept == 2);
    // Steps 0 and 1 are gone: a run that read them again would fail.
    for (int i = 0; i < 2; ++i) std::filesystem::remove(s.steps[static_cast<std::size_t>(i)].data);
    const pipeline::result r = pipeline::animate(plan, {}, {});
    BOOST_TEST(r.log.frames.size() == 5u);
}

BOOST_AUTO_TEST_CASE(kept_reads_render_the_same_frames_as_reads_by_the_run, *utf::timeout(60)) {
    temp_dir dir;
    const series s = burst_series(dir);
    auto o = small_options(3, 1);
    const auto kept = run_capturing(s, o);  // the scan's reads
    o.view.range = kept.result.range.range;      // no scan: the run reads every step
    const auto read = run_capturing(s, o);
    BOOST_TEST(kept.result.range.kept == 1);  // K
    BOOST_TEST(read.result.range.kept == 0);
    BOOST_TEST_REQUIRE(kept.frames.size() == 5u);
    for (const auto& [step, img] : kept.frames)
        BOOST_TEST(max_difference(img, read.frames.at(step)) == 0.0f, "step " << step);
}

namespace {

// The scan of burst_series in `lanes` lanes, per step, keeping the first `keep` steps through a
// pool of `pool` steps (keep == 0 and pool == 0: not keeping).
pipeline::resolved_range scan_in_lanes(const series& s, int lanes, bool skip, int keep, int pool,
                                       pipeline::kept_reads* kept = nullptr) {
    pipeline::range_request rq;
    rq.mode = range_mode::per_step;
    rq.lanes = lanes;
    rq.skip_unreadable = skip;
    rq.pool_steps = pool;
    for (int i = 0; i < keep; ++i) rq.keep.push_back(i);
    return pipeline::resolve_range(s, rq, kept);
}

}  // namespace

BOOST_AUTO_TEST_CASE(a_scan_in_two_lanes_finds_every_steps_range_and_keeps_what_one_lane_keeps, *utf::timeout(60)) {
    temp_dir dir;
    const series s = burst_series(dir);
    const auto one = scan_in_lanes(s, 1, false, 0, 0);
    BOOST_TEST_REQUIRE(one.steps.size() == 5u);
    BOOST_TEST(one.steps[2].hi == 10.0);  // the burst: the oracle that the scan looked at step 2
    for (const int keep : {0, 1, 2}) {
        BOOST_TEST_CONTEXT(keep << " steps kept") {
            const int pool = keep + 2;
            pipeline::kept_reads kept;
            const auto two = scan_in_lanes(s, 2, false, keep, pool, &kept);
            BOOST_TEST(two.scanned == one.scanned);
            for (std::size_t i = 0; i < 5; ++i) {
                BOOST_TEST(two.steps[i].lo == one.steps[i].lo, "step " << i);
                BOOST_TEST(two.steps[i].hi == one.steps[i].hi, "step " << i);
            }
            BOOST_TEST(two.kept == keep);
            BOOST_TEST(kept.by_step.size() == static_cast<std::size_t>(keep));
            for (int i = 0; i < keep; ++i) {
                BOOST_TEST_REQUIRE(kept.by_step.count(i) == 1u, "step " << i);
                // The kept buffer holds the step's voxels: the same range scanned again.
                const auto v = scan_range(kept.by_step.at(i).pieces[0].span(), s.type);
                BOOST_TEST(v.hi == one.steps[static_cast<std::size_t>(i)].hi, "step " << i);
            }
            // Both lanes' buffers together, kept and handed on: at most the run's pool.
            BOOST_TEST(kept.by_step.size() + kept.pool.size() <= static_cast<std::size_t>(pool));
        }
    }
}

BOOST_AUTO_TEST_CASE(a_step_that_cannot_be_read_in_either_lane_stops_the_scan_naming_it_or_is_skipped, *utf::timeout(60)) {
    for (const int bad : {1, 2}) {  // step 1 is lane 1's, step 2 lane 0's (lanes take turns)
        BOOST_TEST_CONTEXT("step " << bad << " truncated") {
            temp_dir dir;
            const series s = burst_series(dir);
            std::filesystem::resize_file(s.steps[static_cast<std::size_t>(bad)].data, 200);
            const std::string name = s.steps[static_cast<std::size_t>(bad)].data.string();
            pipeline::kept_reads kept;
            try {
                (void)scan_in_lanes(s, 2, false, 1, 3, &kept);
                BOOST_ERROR("the scan passed over a truncated step");
            } catch (const error& e) {
                BOOST_TEST(std::string(e.what()).find(name) != std::string::npos, e.what());
            }
            BOOST_TEST(kept.by_step.empty());  // nothing kept from a failed scan
            BOOST_TEST(kept.pool.empty());
            const auto skipped = scan_in_lanes(s, 2, true, 0, 0);
            std::vector<int> want{0, 1, 2, 3, 4};
            want.erase(want.begin() + bad);
            BOOST_TEST(skipped.scanned == want);
        }
    }
}
