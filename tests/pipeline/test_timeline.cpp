// The timeline: frames as points in the series' time. Where frames sit and what they show (pure),
// and the pipeline's frames against single-node references: on a step, between two, nearest,
// for every partitioning, for a still volume, and for a selection of steps.
#include <boost/test/unit_test.hpp>

#include <cstring>
#include <string>

#include "common/divisors.hpp"
#include "common/error.hpp"
#include "fixture.hpp"
#include "pipeline/plan.hpp"
#include "pipeline/timeline.hpp"

using namespace tvvr;
using namespace tvvr::testing;
namespace utf = boost::unit_test;

namespace {

// Four 16x14x12 float steps (a field that moves from step to step).
struct four_steps {
    temp_dir dir;
    series s;
    explicit four_steps(int steps = 4, dims3 d = {16, 14, 12}) {
        write_synth_series(dir.path() / "in", d, scalar_type::f32, steps);
        s = open_series({(dir.path() / "in").string()});
    }
};

// A fixed camera: frames that show the same voxels then render the same picture.
pipeline::options still_camera(int P, int L) {
    pipeline::options o = small_options(P, L);
    o.view.camera.orbit_deg_per_frame = 0;
    o.view.camera.azimuth_deg = 35;
    o.view.camera.elevation_deg = 20;
    return o;
}

// The single-node render of `voxels` (the whole volume, f32) with o's camera at frame 0.
tvvr::image reference_of(const series& s, const std::vector<float>& voxels, const pipeline::options& o) {
    const value_range range = pipeline::resolve_range(s, {.option = o.view.range}).range;
    const box3 all = box3::whole(s.dims);
    const auto bytes = std::as_bytes(std::span<const float>(voxels));
    const render::brick b = render::init_brick(bytes, scalar_type::f32, all, all, s.dims, range);
    tvvr::image img;
    render::render_brick(b, render::make_camera(o.view.camera, s.dims, s.spacing, 0), render::load_transfer_function(o.view.transfer_function, range),
                         o.view.render, img);
    return img;
}

std::vector<float> floats_of(const std::vector<std::byte>& raw) {
    std::vector<float> v(raw.size() / sizeof(float));
    std::memcpy(v.data(), raw.data(), raw.size());
    return v;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(timeline)

BOOST_AUTO_TEST_CASE(frames_spread_evenly_over_the_steps_and_those_on_a_step_show_it_alone) {
    four_steps d;
    // 4 steps at indices 0..3 (synth series have no physical times), 7 frames: every half step.
    const pipeline::timeline t = pipeline::make_timeline(d.s, std::nullopt, 7, pipeline::time_interpolation::linear);
    BOOST_TEST(!t.physical_times);
    BOOST_TEST_REQUIRE(t.size() == 7);
    for (int f = 0; f < 7; ++f) {
        const pipeline::frame_point& p = t.frames[static_cast<std::size_t>(f)];
        BOOST_TEST_CONTEXT("frame " << f) {
            BOOST_TEST(p.number == f);
            BOOST_TEST(p.time == 0.5 * f);
            BOOST_TEST(p.step0 == f / 2);
            if (f % 2 == 0) {
                BOOST_TEST(!p.blends());
            } else {
                BOOST_TEST(p.step1 == f / 2 + 1);
                BOOST_TEST(p.weight == 0.5f);
            }
        }
    }
    // Without --frames: one frame on each step.
    const pipeline::timeline one = pipeline::make_timeline(d.s, std::nullopt, 0, pipeline::time_interpolation::linear);
    BOOST_TEST_REQUIRE(one.size() == 4);
    for (int f = 0; f < 4; ++f) {
        BOOST_TEST(one.frames[static_cast<std::size_t>(f)].step0 == f);
        BOOST_TEST(!one.frames[static_cast<std::size_t>(f)].blends());
    }
}

BOOST_AUTO_TEST_CASE(nearest_picks_the_closer_step_and_halfway_the_later) {
    four_steps d;
    // 10 frames over steps 0..3: frame f at time f / 3.
    const pipeline::timeline t = pipeline::make_timeline(d.s, std::nullopt, 10, pipeline::time_interpolation::nearest);
    const int expected[10] = {0, 0, 1, 1, 1, 2, 2, 2, 3, 3};
    for (int f = 0; f < 10; ++f) {
        BOOST_TEST(!t.frames[static_cast<std::size_t>(f)].blends());
        BOOST_TEST(t.frames[static_cast<std::size_t>(f)].step0 == expected[f], "frame " << f);
    }
    const pipeline::timeline half = pipeline::make_timeline(d.s, std::nullopt, 7, pipeline::time_interpolation::nearest);
    BOOST_TEST(half.frames[1].step0 == 1);  // time 0.5: halfway goes to the later step
}

BOOST_AUTO_TEST_CASE(physical_times_place_frames_by_time_not_by_index) {
    // flow.pvd: three steps at times 0, 0.25 and 0.75 (written by VTK, tests/data/formats).
    const char* src = std::getenv("TVVR_SOURCE_DIR");
    BOOST_TEST_REQUIRE(src != nullptr);
    const series s = open_series({(std::filesystem::path(src) / "tests/data/formats/pvd/flow.pvd").string()});
    const pipeline::timeline t = pipeline::make_timeline(s, std::nullopt, 4, pipeline::time_interpolation::linear);
    BOOST_TEST(t.physical_times);
    BOOST_TEST_REQUIRE(t.size() == 4);
    BOOST_TEST(t.frames[1].time == 0.25);  // on step 1
    BOOST_TEST(!t.frames[1].blends());
    BOOST_TEST(t.frames[1].step0 == 1);
    BOOST_TEST(t.frames[2].time == 0.5);  // halfway between 0.25 and 0.75
    BOOST_TEST(t.frames[2].step0 == 1);
    BOOST_TEST(t.frames[2].step1 == 2);
    BOOST_TEST(t.frames[2].weight == 0.5f);
    BOOST_TEST(t.frames[3].step0 == 2);
}

BOOST_AUTO_TEST_CASE(steps_select_before_the_timeline_is_built) {
    four_steps d(6);
    BOOST_TEST((pipeline::parse_step_selection("1:4:2").first == 1));
    const pipeline::timeline t =
        pipeline::make_timeline(d.s, pipeline::parse_step_selection("1:4:2"), 0, pipeline::time_interpolation::linear);
    BOOST_TEST((t.steps == std::vector<int>{1, 3}));
    BOOST_TEST_REQUIRE(t.size() == 2);
    BOOST_TEST(t.frames[0].number == 0);  // frame numbers are the timeline's
    BOOST_TEST(t.frames[0].step0 == 1);
    BOOST_TEST(t.frames[1].step0 == 3);
    const pipeline::timeline one = pipeline::make_timeline(d.s, pipeline::parse_step_selection("5"), 3, pipeline::time_interpolation::linear);
    BOOST_TEST(one.size() == 3);
    for (const auto& p : one.frames) BOOST_TEST((p.step0 == 5 && !p.blends()));
    auto usage = [](const std::string& text) {
        try {
            (void)pipeline::parse_step_selection(text);
        } catch (const tvvr::usage_error& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    BOOST_TEST(usage("3:1") == "--steps 3:1: LAST comes before FIRST");
    BOOST_TEST(usage("0:4:0") == "--steps 0:4:0: the stride must be at least 1");
    BOOST_TEST(usage("a:b").find("--steps a:b: expected FIRST:LAST[:STRIDE]") == 0);
    BOOST_TEST(usage("1:2:3:4").find("expected FIRST:LAST[:STRIDE]") != std::string::npos);
    BOOST_CHECK_THROW((void)pipeline::make_timeline(d.s, pipeline::parse_step_selection("2:9"), 0, pipeline::time_interpolation::linear),
                      tvvr::error);
}

BOOST_AUTO_TEST_CASE(the_plan_reads_each_step_once_and_counts_steps_and_frames_apart) {
    four_steps d;
    auto o = still_camera(2, 1);
    o.frames = 7;
    const pipeline::run_plan p = pipeline::make_plan(d.s, o);
    BOOST_TEST(p.frames() == 7);
    BOOST_TEST((p.read_steps == std::vector<int>{0, 1, 2, 3}));
    BOOST_TEST(p.blends);
    // A blend holds two steps, and each group's nodes hold views of up to node_parts_held(W)
    // steps (bricks: the parts are views of the read buffers).
    BOOST_TEST(p.io.pool_steps == o.io.readahead + 3 + 1 * pipeline::node_parts_held(p.flow.window));
    o.interpolation = pipeline::time_interpolation::nearest;
    const pipeline::run_plan n = pipeline::make_plan(d.s, o);
    BOOST_TEST(!n.blends);
    BOOST_TEST(n.shared_steps);  // 7 frames of 4 steps: nearest shows some steps twice
    BOOST_TEST(n.io.pool_steps == o.io.readahead + 2 + 1 * pipeline::node_parts_held(n.flow.window));
}

BOOST_AUTO_TEST_CASE(interpolated_frames_at_step_times_equal_that_steps_frames, *utf::timeout(120)) {
    four_steps d;
    auto o = still_camera(2, 1);
    const captured plain = run_capturing(d.s, o);
    o.frames = 7;
    const captured between = run_capturing(d.s, o);
    BOOST_TEST_REQUIRE(between.frames.size() == 7u);
    for (int st = 0; st < 4; ++st)
        BOOST_TEST(between.frames.at(2 * st).rgba == plain.frames.at(st).rgba, "frame " << 2 * st << " against step " << st);
    BOOST_TEST(between.result.steps_read == 4);
}

BOOST_AUTO_TEST_CASE(a_midway_frame_equals_the_render_of_the_mean_volume, *utf::timeout(120)) {
    four_steps d;
    const std::vector<float> a = floats_of(read_step(d.s, 1)), b = floats_of(read_step(d.s, 2));
    std::vector<float> mean(a.size());
    for (std::size_t i = 0; i < a.size(); ++i) mean[i] = 0.5f * a[i] + 0.5f * b[i];
    for (const auto dist : {pipeline::distribution::bricks, pipeline::distribution::slices}) {
        auto o = still_camera(3, 1);
        o.flow.dist = dist;
        o.frames = 7;  // frame 3 sits at time 1.5
        const captured c = run_capturing(d.s, o);
        const tvvr::image ref = reference_of(d.s, mean, o);
        const float diff = max_difference(c.frames.at(3), ref);
        BOOST_TEST(diff <= 1e-5f, pipeline::distribution_name(dist) << ": the midway frame differs by " << diff);
        // And it is a frame of its own, not one of the steps'.
        BOOST_TEST(max_difference(c.frames.at(3), c.frames.at(2)) > 1e-3f);
        BOOST_TEST(max_difference(c.frames.at(3), c.frames.at(4)) > 1e-3f);
    }
}

BOOST_AUTO_TEST_CASE(nearest_frames_are_the_closer_steps_frames, *utf::timeout(120)) {
    four_steps d;
    auto o = still_camera(2, 2);
    const captured plain = run_capturing(d.s, o);
    o.frames = 10;
    o.interpolation = pipeline::time_interpolation::nearest;
    const captured c = run_capturing(d.s, o);
    const int expected[10] = {0, 0, 1, 1, 1, 2, 2, 2, 3, 3};
    BOOST_TEST_REQUIRE(c.frames.size() == 10u);
    for (int f = 0; f < 10; ++f) BOOST_TEST(c.frames.at(f).rgba == plain.frames.at(expected[f]).rgba, "frame " << f);
    BOOST_TEST(c.result.steps_read == 4);
}

BOOST_AUTO_TEST_CASE(every_P_and_L_give_the_same_frames_with_frames, *utf::timeout(240)) {
    four_steps d;
    auto o = small_options(1, 1);  // the orbit turns by frame
    o.frames = 9;
    const captured one = run_capturing(d.s, o);
    BOOST_TEST_REQUIRE(one.frames.size() == 9u);
    for (int P = 1; P <= 4; ++P)
        for (int L : divisors(P)) {
            o.flow.processors = P;
            o.flow.partitions = L;
            const captured c = run_capturing(d.s, o);
            BOOST_TEST_CONTEXT("P " << P << " L " << L) {
                BOOST_TEST_REQUIRE(c.frames.size() == 9u);
                BOOST_TEST(c.mixed == 0);
                for (int f = 0; f < 9; ++f) BOOST_TEST(max_difference(c.frames.at(f), one.frames.at(f)) <= 1e-5f, "frame " << f);
            }
        }
}

BOOST_AUTO_TEST_CASE(direct_distribution_gives_the_same_frames_with_frames_for_every_L, *utf::timeout(240)) {
    four_steps d;
    auto o = small_options(1, 1);
    o.frames = 9;
    const captured one = run_capturing(d.s, o);
    BOOST_TEST_REQUIRE(one.frames.size() == 9u);
    const value_range range = pipeline::resolve_range(d.s, {}).range;
    // Each step's read buffers go to the last group that shows it, copies to the others; a node
    // keeps them while its frames show the step, and gives them back to the pool after.
    for (const auto interp : {pipeline::time_interpolation::linear, pipeline::time_interpolation::nearest})
        for (const auto& [P, L] : {std::pair{2, 1}, {3, 1}, {4, 2}, {4, 4}}) {
            const int gs = P / L;
            const auto store = d.dir.path() / ("bricked" + std::to_string(gs));
            if (!std::filesystem::exists(store)) convert_to_bricked(d.s, store, gs, range);
            const series bricked = open_series({store.string()});
            o.flow.processors = P;
            o.flow.partitions = L;
            o.flow.dist = pipeline::distribution::direct;
            o.interpolation = interp;
            const pipeline::run_plan plan = pipeline::make_plan(bricked, o);
            BOOST_TEST(plan.io.pool_steps == o.io.readahead + 2 + (plan.blends ? 1 : 0) + L * pipeline::node_parts_held(plan.flow.window));
            const captured c = run_capturing(bricked, o);
            BOOST_TEST_CONTEXT((interp == pipeline::time_interpolation::linear ? "linear" : "nearest") << " P " << P << " L " << L) {
                BOOST_TEST_REQUIRE(c.frames.size() == 9u);
                BOOST_TEST(c.mixed == 0);
                BOOST_TEST(c.result.steps_read == 4);
                if (interp == pipeline::time_interpolation::linear)
                    for (int f = 0; f < 9; ++f) BOOST_TEST(max_difference(c.frames.at(f), one.frames.at(f)) <= 1e-5f, "frame " << f);
            }
            if (interp == pipeline::time_interpolation::nearest) {  // frame f shows step round(3 f / 8), halfway the later
                const int nearest[9] = {0, 0, 1, 1, 2, 2, 2, 3, 3};
                pipeline::options plain = o;
                plain.frames = 0;
                plain.view.camera.orbit_deg_per_frame = 0;
                for (int f : {0, 4, 8}) {
                    pipeline::options at = plain;
                    at.view.camera.azimuth_deg = o.view.camera.azimuth_deg + o.view.camera.orbit_deg_per_frame * f;
                    const float diff = max_difference(c.frames.at(f), reference_frame(d.s, nearest[f], at));
                    BOOST_TEST(diff <= 1e-5f, "nearest P " << P << " L " << L << " frame " << f << " differs by " << diff);
                }
            }
        }
}

BOOST_AUTO_TEST_CASE(a_still_volume_is_read_once_for_all_its_frames, *utf::timeout(120)) {
    four_steps d(1, {20, 18, 16});
    auto o = small_options(2, 1);
    o.view.range = value_range{0, 1};  // no scan: every byte the run reads is its own
    o.frames = 12;
    o.view.camera.orbit_deg_per_frame = 30;
    o.io.readahead = 3;
    const captured c = run_capturing(d.s, o);
    BOOST_TEST_REQUIRE(c.frames.size() == 12u);
    BOOST_TEST(c.result.steps_read == 1);
    BOOST_TEST(c.result.bytes_read == d.s.steps[0].length);
    // The orbit turns by frame: frame f is the still volume seen from 30 f degrees further round,
    // as the single-node render of that view has it.
    for (int f : {0, 5, 11}) {
        pipeline::options at = o;
        at.view.camera.orbit_deg_per_frame = 0;
        at.view.camera.azimuth_deg = o.view.camera.azimuth_deg + 30.0 * f;
        const float diff = max_difference(c.frames.at(f), reference_frame(d.s, 0, at));
        BOOST_TEST(diff <= 1e-5f, "frame " << f << " differs by " << diff);
    }
}

BOOST_AUTO_TEST_CASE(a_selection_renders_only_its_steps_under_the_timelines_numbers, *utf::timeout(120)) {
    four_steps d(6);
    auto o = still_camera(2, 1);
    const captured all = run_capturing(d.s, o);
    o.steps = pipeline::parse_step_selection("1:5:2");
    const captured some = run_capturing(d.s, o);
    BOOST_TEST_REQUIRE(some.frames.size() == 3u);
    BOOST_TEST(some.result.steps_read == 3);
    for (int f = 0; f < 3; ++f) BOOST_TEST(some.frames.at(f).rgba == all.frames.at(1 + 2 * f).rgba, "frame " << f);
    for (const auto& r : some.result.log.frames) BOOST_TEST(r.step == 1 + 2 * r.frame);
}

BOOST_AUTO_TEST_CASE(blending_is_voxel_by_voxel_in_double_held_as_float_or_double) {
    const std::uint8_t a[3] = {0, 10, 255}, b[3] = {255, 20, 0};
    float out[3];
    pipeline::blend_voxels(std::as_bytes(std::span(a)), std::as_bytes(std::span(b)), scalar_type::u8, 0.25f,
                           std::as_writable_bytes(std::span(out)));
    BOOST_TEST(out[0] == 63.75f);
    BOOST_TEST(out[1] == 12.5f);
    BOOST_TEST(out[2] == 191.25f);
    BOOST_TEST((pipeline::blend_type(scalar_type::i32) == scalar_type::f64));
    const std::int32_t c[1] = {16777217}, e[1] = {16777219};
    double wide[1];
    pipeline::blend_voxels(std::as_bytes(std::span(c)), std::as_bytes(std::span(e)), scalar_type::i32, 0.5f,
                           std::as_writable_bytes(std::span(wide)));
    BOOST_TEST(wide[0] == 16777218.0);  // not representable in a float
}

BOOST_AUTO_TEST_SUITE_END()
