// The host's frame output end to end: the movie holds one frame per step in step order whatever
// group finished first, PNG frames carry annotations, EXR frames are the same with and without.
#include <boost/test/unit_test.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>

#include "common/error.hpp"
#include "fixture.hpp"
#include "output/frame.hpp"
#include "render/camera_path.hpp"
#include "support/movie_probe.hpp"

using namespace tvvr;
using namespace tvvr::testing;
namespace utf = boost::unit_test;

namespace {

// BT.601 limited-range luma of an 8-bit RGB picture, as swscale makes it for the encoder.
std::vector<double> luma_of(const output::rgb_image& img) {
    std::vector<double> y(static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height));
    for (std::size_t i = 0; i < y.size(); ++i)
        y[i] = 16 + 219.0 * (0.299 * img.rgb[3 * i] + 0.587 * img.rgb[3 * i + 1] + 0.114 * img.rgb[3 * i + 2]) / 255.0;
    return y;
}
double mean_abs(const std::vector<double>& a, const std::vector<unsigned char>& b) {
    double s = 0;
    for (std::size_t i = 0; i < a.size(); ++i) s += std::abs(a[i] - b[i]);
    return s / static_cast<double>(a.size());
}

}  // namespace

BOOST_AUTO_TEST_SUITE(frame_output)

BOOST_AUTO_TEST_CASE(the_movie_has_one_frame_per_step_in_step_order_from_three_groups, *utf::timeout(120)) {
    temp_dir dir;
    const int steps = 7;
    write_synth_series(dir.path() / "data", {24, 20, 16}, scalar_type::f32, steps);
    const series s = open_series({(dir.path() / "data").string()});
    pipeline::options o = small_options(3, 3);  // three groups of one: frames arrive out of order
    o.view.camera.width = 64;
    o.view.camera.height = 48;
    o.view.camera.orbit_deg_per_frame = 25;  // each frame clearly different
    o.output.write_frames = true;
    o.output.out_dir = dir.path() / "out";
    o.output.format = pipeline::frame_format::png;
    o.output.movie = dir.path() / "out" / "movie.mp4";
    o.output.movie_settings.fps = 10;
    o.output.movie_settings.crf = 10;
    const pipeline::result r = pipeline::animate(s, o);
    BOOST_TEST(r.movie_frames == steps);
    const test::movie_probe m = test::probe_movie(o.output.movie);
    BOOST_TEST(m.codec == AV_CODEC_ID_H264);
    BOOST_TEST(m.pix_fmt == AV_PIX_FMT_YUV420P);
    BOOST_TEST(m.rate.num == 10);
    BOOST_TEST(m.rate.den == 1);
    BOOST_TEST_REQUIRE(m.frames() == steps);
    // Movie frame k is PNG frame k: the closest of all the PNGs, by far.
    std::vector<std::vector<double>> png;
    for (int i = 0; i < steps; ++i) png.push_back(luma_of(output::read_png(o.output.out_dir / output::frame_name(i, output::format::png))));
    for (int k = 0; k < steps; ++k) {
        int best = -1;
        double best_d = 1e9;
        for (int i = 0; i < steps; ++i) {
            const double d = mean_abs(png[static_cast<std::size_t>(i)], m.luma[static_cast<std::size_t>(k)]);
            if (d < best_d) {
                best_d = d;
                best = i;
            }
        }
        BOOST_TEST(best == k, "movie frame " << k << " looks like step " << best);
        BOOST_TEST(best_d < 3.0);
    }
}

BOOST_AUTO_TEST_CASE(a_resumed_movie_is_made_from_every_frame_file_in_timeline_order, *utf::timeout(120)) {
    temp_dir dir;
    write_synth_series(dir.path() / "data", {24, 20, 16}, scalar_type::f32, 3);
    const series s = open_series({(dir.path() / "data").string()});
    pipeline::options o = small_options(2, 1);
    o.view.camera.width = 64;
    o.view.camera.height = 48;
    o.view.camera.orbit_deg_per_frame = 25;
    o.frames = 6;  // more frames than steps
    o.output.write_frames = true;
    o.output.out_dir = dir.path() / "out";
    o.output.format = pipeline::frame_format::png;
    o.output.movie = dir.path() / "out" / "movie.mp4";
    o.output.movie_settings.crf = 10;
    // What tvvr render --resume --movie passes when frames 1 and 4 are missing, on another P.
    (void)pipeline::animate(s, o);
    std::filesystem::remove(o.output.movie);
    for (int f : {1, 4}) std::filesystem::remove(o.output.out_dir / output::frame_name(f, output::format::png));
    o.flow.processors = 3;
    o.only_frames = {1, 4};
    o.output.resume = true;  // the movie from the frame files
    const pipeline::result r = pipeline::animate(s, o);
    BOOST_TEST(r.log.frames.size() == 2u);
    BOOST_TEST(r.movie_frames == 6);
    const test::movie_probe m = test::probe_movie(o.output.movie);
    BOOST_TEST_REQUIRE(m.frames() == 6);
    for (int k = 0; k < 6; ++k) {  // movie frame k is PNG frame k, the closest of all by far
        const auto png = luma_of(output::read_png(o.output.out_dir / output::frame_name(k, output::format::png)));
        BOOST_TEST(mean_abs(png, m.luma[static_cast<std::size_t>(k)]) < 3.0, "movie frame " << k);
        if (k > 0) {
            const auto before = luma_of(output::read_png(o.output.out_dir / output::frame_name(k - 1, output::format::png)));
            BOOST_TEST(mean_abs(before, m.luma[static_cast<std::size_t>(k)]) > mean_abs(png, m.luma[static_cast<std::size_t>(k)]));
        }
    }
    // A frame file missing at the end: no movie, an error naming the frame.
    std::filesystem::remove(o.output.movie);
    std::filesystem::remove(o.output.out_dir / output::frame_name(5, output::format::png));
    o.only_frames = {2};
    try {
        (void)pipeline::animate(s, o);
        BOOST_FAIL("a movie with a frame missing was made");
    } catch (const tvvr::error& e) {
        BOOST_TEST(std::string(e.what()).find("frame_0005.png: --movie with --resume: the frame is missing") != std::string::npos, e.what());
    }
    BOOST_TEST(!std::filesystem::exists(o.output.movie));
    // EXR frames alone cannot make it: refused before anything runs.
    o.output.format = pipeline::frame_format::exr;
    BOOST_CHECK_THROW((void)pipeline::make_plan(s, o), tvvr::error);
}

BOOST_AUTO_TEST_CASE(png_frames_are_annotated_and_exr_frames_are_identical_with_and_without, *utf::timeout(120)) {
    temp_dir dir;
    write_synth_series(dir.path() / "data", {16, 16, 16}, scalar_type::f32, 2);
    const series s = open_series({(dir.path() / "data").string()});
    pipeline::options o = small_options(2, 1);
    o.view.camera.width = 96;
    o.view.camera.height = 80;
    o.output.write_frames = true;
    o.output.format = pipeline::frame_format::both;
    o.output.out_dir = dir.path() / "plain";
    o.output.annotations = output::parse_annotations("none");
    pipeline::animate(s, o);
    o.output.out_dir = dir.path() / "annotated";
    o.output.annotations = output::parse_annotations("time,legend,outline,axes");
    o.output.annotations.title = "a title";
    pipeline::animate(s, o);
    for (int i = 0; i < 2; ++i) {
        const auto a = output::read_exr(dir.path() / "plain" / output::frame_name(i, output::format::exr));
        const auto b = output::read_exr(dir.path() / "annotated" / output::frame_name(i, output::format::exr));
        BOOST_TEST(a.image.rgba == b.image.rgba, boost::test_tools::per_element());
        BOOST_TEST(b.attributes.time_label == (i == 0 ? "step 1 / 2" : "step 2 / 2"));
        BOOST_TEST(b.attributes.title == "a title");
        const auto pa = output::read_png(dir.path() / "plain" / output::frame_name(i, output::format::png));
        const auto pb = output::read_png(dir.path() / "annotated" / output::frame_name(i, output::format::png));
        std::size_t changed = 0;
        for (std::size_t k = 0; k < pa.rgb.size(); ++k) changed += pa.rgb[k] != pb.rgb[k];
        BOOST_TEST(changed > pa.rgb.size() / 50);  // legend, labels, outline, axes drawn
        // The bare PNG is the EXR's pixels over the background (within the EXR's half rounding).
        const auto from_exr = output::over_background(a.image, o.output.background);
        int off = 0;
        for (std::size_t k = 0; k < pa.rgb.size(); ++k) off += std::abs(int(pa.rgb[k]) - int(from_exr.rgb[k])) > 1;
        BOOST_TEST(off == 0);
    }
}

BOOST_AUTO_TEST_CASE(every_frame_of_a_camera_path_equals_its_single_node_render_and_records_its_camera, *utf::timeout(120)) {
    temp_dir dir;
    const int steps = 6;
    write_synth_series(dir.path() / "data", {20, 18, 16}, scalar_type::f32, steps);
    const series s = open_series({(dir.path() / "data").string()});
    const auto path_file = dir.path() / "path.json";
    std::ofstream(path_file) << R"({"keyframes": [
        {"frame": 0, "azimuth": 10, "elevation": 15, "distance": 2.2},
        {"frame": 2, "azimuth": 80, "roll": 20, "zoom": 1.3, "focus": [8, 8, 6]},
        {"frame": 5, "azimuth": 200, "elevation": 60, "distance": 1.6, "roll": -10}]})";
    pipeline::options o = small_options(4, 2);
    o.view.camera.orbit_deg_per_frame = 0;
    o.view.camera_path = path_file;
    o.output.write_frames = true;
    o.output.out_dir = dir.path() / "out";
    o.output.format = pipeline::frame_format::exr;
    const captured c = run_capturing(s, o);
    const render::camera_path path = render::load_camera_path(path_file.string());
    BOOST_TEST(c.frames.size() == static_cast<std::size_t>(steps));
    const value_range range = pipeline::resolve_range(s, {.option = o.view.range}).range;
    const render::transfer_function tf = render::load_transfer_function(o.view.transfer_function, range);
    for (int st = 0; st < steps; ++st) {
        tvvr::camera_params p = render::camera_at(path, o.view.camera, st);
        const std::vector<std::byte> voxels = read_step(s, st);
        const box3 all = box3::whole(s.dims);
        const render::brick b = render::init_brick(voxels, s.type, all, all, s.dims, range);
        tvvr::image ref;
        render::render_brick(b, render::make_camera(p, s.dims, s.spacing, st), tf, o.view.render, ref);
        const float diff = max_difference(c.frames.at(st), ref);
        BOOST_TEST(diff <= 1e-5f, "step " << st << " differs by " << diff);
        const auto exr = output::read_exr(o.output.out_dir / output::frame_name(st, output::format::exr));
        BOOST_TEST(exr.attributes.camera.azimuth_deg == p.azimuth_deg, boost::test_tools::tolerance(1e-4));
        BOOST_TEST(exr.attributes.camera.zoom == p.zoom, boost::test_tools::tolerance(1e-5));
        BOOST_TEST(exr.attributes.camera.roll_deg == p.roll_deg, boost::test_tools::tolerance(1e-4));
        BOOST_TEST_REQUIRE(exr.attributes.camera.focus.has_value());
        const auto& rec = *std::find_if(c.result.log.cameras.begin(), c.result.log.cameras.end(), [&](const auto& r) { return r.frame == st; });
        BOOST_TEST(rec.azimuth_deg == p.azimuth_deg, boost::test_tools::tolerance(1e-12));
        BOOST_TEST(rec.elevation_deg == p.elevation_deg, boost::test_tools::tolerance(1e-12));
    }
    // The keyframes themselves are met exactly.
    BOOST_TEST(render::camera_at(path, o.view.camera, 2).azimuth_deg == 80.0, boost::test_tools::tolerance(1e-12));
}

BOOST_AUTO_TEST_CASE(orbit_frames_record_their_own_azimuth_not_the_first, *utf::timeout(60)) {
    temp_dir dir;
    write_synth_series(dir.path() / "data", {12, 12, 12}, scalar_type::f32, 3);
    const series s = open_series({(dir.path() / "data").string()});
    pipeline::options o = small_options(1, 1);
    o.view.camera.azimuth_deg = 20;
    o.view.camera.orbit_deg_per_frame = 15;
    o.output.write_frames = true;
    o.output.out_dir = dir.path() / "out";
    pipeline::animate(s, o);
    for (int st = 0; st < 3; ++st)
        BOOST_TEST(output::read_exr(o.output.out_dir / output::frame_name(st, output::format::exr)).attributes.camera.azimuth_deg == 20.0 + 15.0 * st,
                   boost::test_tools::tolerance(1e-4));
}

BOOST_AUTO_TEST_SUITE_END()

namespace {
// Tables equal entry for entry: the ray caster sees the same transfer function.
bool same_table(const render::transfer_function& a, const render::transfer_function& b) {
    const auto ta = render::make_table(a, 1.0), tb = render::make_table(b, 1.0);
    for (std::size_t i = 0; i < ta.entries.size(); ++i)
        for (std::size_t k = 0; k < 4; ++k)
            if (std::fabs(ta.entries[i][k] - tb.entries[i][k]) > 1e-6f) return false;
    return true;
}
}  // namespace

BOOST_AUTO_TEST_CASE(a_path_that_changes_colour_map_and_opacity_renders_every_frame_as_one_node_does, *utf::timeout(120)) {
    temp_dir dir;
    const int steps = 6;
    write_synth_series(dir.path() / "data", {20, 18, 16}, scalar_type::f32, steps);
    const series s = open_series({(dir.path() / "data").string()});
    const auto path_file = dir.path() / "path.json";
    std::ofstream(path_file) << R"json({"keyframes": [
        {"frame": 0, "azimuth": 10, "tf": "Cool to Warm", "opacity_scale": 0.5},
        {"frame": 3, "azimuth": 60, "tf": "Viridis (matplotlib)", "opacity_scale": 2},
        {"frame": 5, "azimuth": 120, "tf": "Viridis (matplotlib)"}]})json";
    pipeline::options o = small_options(4, 2);
    o.view.camera.orbit_deg_per_frame = 0;
    o.view.camera_path = path_file;
    const captured c = run_capturing(s, o);
    BOOST_TEST_REQUIRE(c.frames.size() == static_cast<std::size_t>(steps));
    pipeline::options one = o;
    one.flow.processors = one.flow.partitions = 1;
    const pipeline::run_plan plan = pipeline::make_plan(s, one);
    const value_range range = pipeline::resolve_range(s, {}).range;
    for (int st = 0; st < steps; ++st) {
        const std::vector<std::byte> voxels = read_step(s, st);
        const box3 all = box3::whole(s.dims);
        const render::brick b = render::init_brick(voxels, s.type, all, all, s.dims, range);
        tvvr::image ref;
        render::render_brick(b, plan.camera_for(plan.point(st)), plan.tf_of(plan.point(st)), o.view.render, ref);
        const float diff = max_difference(c.frames.at(st), ref);
        BOOST_TEST(diff <= 1e-5f, "step " << st << " differs by " << diff);
    }
    // At a keyframe the map is the keyframe's, with its opacity scale; past the last scale it holds.
    auto preset = [&](const char* name, double scale) {
        render::tf_request rq;
        rq.preset_or_path = name;
        rq.opacity_scale = scale;
        return render::load_transfer_function(rq, range);
    };
    BOOST_TEST(same_table(plan.tf_of(plan.point(0)), preset("Cool to Warm", 0.5)));
    BOOST_TEST(same_table(plan.tf_of(plan.point(3)), preset("Viridis (matplotlib)", 2)));
    BOOST_TEST(same_table(plan.tf_of(plan.point(4)), preset("Viridis (matplotlib)", 2)));
    // Between two different maps a blend, a third of the way at frame 1, the scale too.
    const auto mid = plan.tf_of(plan.point(1));
    BOOST_TEST(mid.opacity_scale == 0.5 + (2.0 - 0.5) / 3.0, boost::test_tools::tolerance(1e-12));
    BOOST_TEST(!same_table(mid, preset("Cool to Warm", mid.opacity_scale)));
    BOOST_TEST(!same_table(mid, preset("Viridis (matplotlib)", mid.opacity_scale)));
    BOOST_TEST(same_table(mid, render::blend(preset("Cool to Warm", 1), preset("Viridis (matplotlib)", 1), 1.0 / 3.0, mid.opacity_scale)));
}

BOOST_AUTO_TEST_CASE(time_keyframes_follow_the_series_times_and_are_refused_outside_them, *utf::timeout(60)) {
    // flow.pvd: three steps at times 0, 0.25 and 0.75 (written by VTK, tests/data/formats).
    const char* src = std::getenv("TVVR_SOURCE_DIR");
    BOOST_TEST_REQUIRE(src != nullptr);
    const series s = open_series({(std::filesystem::path(src) / "tests/data/formats/pvd/flow.pvd").string()});
    BOOST_TEST_REQUIRE(s.size() == 3);
    temp_dir dir;
    const auto path_file = dir.path() / "path.json";
    std::ofstream(path_file) << R"([{"time": 0, "azimuth": 0}, {"time": 0.5, "azimuth": 90}, {"time": 0.75, "azimuth": 100}])";
    pipeline::options o = small_options(2, 2);
    o.view.camera.orbit_deg_per_frame = 0;
    o.view.camera_path = path_file;
    const pipeline::run_plan plan = pipeline::make_plan(s, o);
    BOOST_TEST(!plan.view.path.by_time);
    BOOST_TEST_REQUIRE(plan.view.path.keys.size() == 3u);
    BOOST_TEST(plan.view.path.keys[0].at == 0.0);
    BOOST_TEST(plan.view.path.keys[1].at == 1.5);  // halfway from 0.25 (step 1) to 0.75 (step 2)
    BOOST_TEST(plan.view.path.keys[2].at == 2.0);
    BOOST_TEST(plan.params_for(plan.point(2)).azimuth_deg == 100.0, boost::test_tools::tolerance(1e-12));
    // Partitioned equals single-node on it too.
    const captured c = run_capturing(s, o);
    const value_range range = pipeline::resolve_range(s, {}).range;
    for (int st = 0; st < 3; ++st) {
        const box3 all = box3::whole(s.dims);
        const render::brick b = render::init_brick(read_step(s, st), s.type, all, all, s.dims, range);
        tvvr::image ref;
        render::render_brick(b, plan.camera_for(plan.point(st)), plan.view.tf, o.view.render, ref);
        BOOST_TEST(max_difference(c.frames.at(st), ref) <= 1e-5f, "step " << st);
    }
    auto what = [&](const std::string& json, const series& in) {
        std::ofstream(path_file) << json;
        try {
            (void)pipeline::make_plan(in, o);
        } catch (const tvvr::error& e) {
            return std::string(e.what());
        }
        return std::string("(no error)");
    };
    BOOST_TEST(what(R"([{"time": 0, "azimuth": 0}, {"time": 0.9, "azimuth": 90}])", s) ==
               path_file.string() + ": keyframe 1 (\"time\": 0.9): outside the series' times 0 .. 0.75");
    temp_dir plain;
    write_synth_series(plain.path(), {8, 8, 8}, scalar_type::f32, 2);
    BOOST_TEST(what(R"([{"time": 0, "azimuth": 0}])", open_series({plain.path().string()})) ==
               path_file.string() + ": keyframe 0 (\"time\": 0): the series has no physical times; place keyframes with \"frame\"");
}
