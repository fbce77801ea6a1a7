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

BOOST_AUTO_TEST_CASE(a_series_that_fits_is_read_once_the_scans_reads_render_the_frames, *utf::timeout(60)) {
    temp_dir dir;
    const series s = burst_series(dir);
    const auto o = small_options(2, 1);
    const pipeline::run_plan plan = pipeline::make_plan(s, o);
    BOOST_TEST(plan.range.kept == 5);
    BOOST_TEST_REQUIRE(plan.io.kept != nullptr);
    BOOST_TEST(plan.io.kept->by_step.size() == 5u);
    BOOST_TEST(plan.io.pool_steps >= 5);
    // The files are gone: a run that read them again would fail.
    for (const auto& f : s.steps) std::filesystem::remove(f.data);
    captured c;
    pipeline::run_hooks hooks;
    hooks.on_image = [&c](int step, const tvvr::image& img) { c.frames.emplace(step, img); };
    const pipeline::result r = pipeline::animate(plan, {}, hooks);
    BOOST_TEST(r.log.frames.size() == 5u);
    BOOST_TEST(plan.io.kept->by_step.empty());  // taken by the run
    BOOST_TEST(r.log.frames.size() == c.frames.size());
}

BOOST_AUTO_TEST_CASE(kept_reads_render_the_same_frames_as_reads_by_the_run, *utf::timeout(60)) {
    temp_dir dir;
    const series s = burst_series(dir);
    auto o = small_options(3, 1);
    const auto kept = run_capturing(s, o);  // the scan's reads
    o.view.range = kept.result.range.range;      // no scan: the run reads every step
    const auto read = run_capturing(s, o);
    BOOST_TEST(kept.result.range.kept == 5);
    BOOST_TEST(read.result.range.kept == 0);
    BOOST_TEST_REQUIRE(kept.frames.size() == 5u);
    for (const auto& [step, img] : kept.frames)
        BOOST_TEST(max_difference(img, read.frames.at(step)) == 0.0f, "step " << step);
}
