// How the picture looks, through the real binary (issue 27), on files written by netCDF4, h5py
// and VTK (tests/data/formats/make_look.py, make_fixtures.py): masked voxels and their NaN
// colour, the log scale, the legend's caption, the time label's units, the clip warning.
#include <boost/test/unit_test.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "output/frame.hpp"
#include "support/files.hpp"
#include "support/spawn.hpp"
#include "support/temp_dir.hpp"

namespace {

namespace fs = std::filesystem;
using tvvr::test::temp_dir;
using tvvr::testing::child_result;
using tvvr::testing::run_tvvr;

std::string fixture(const std::string& rel) {
    const char* s = std::getenv("TVVR_SOURCE_DIR");
    BOOST_TEST_REQUIRE(s != nullptr);
    return (fs::path(s) / "tests/data/formats" / rel).string();
}

// tvvr render INPUT -o DIR with `extra`; the run must succeed.
child_result render(const temp_dir& d, const std::string& input, const std::string& out, std::vector<std::string> extra) {
    std::vector<std::string> args = {"render", input, "-o", (d / out).string(), "-q"};
    args.insert(args.end(), extra.begin(), extra.end());
    child_result r = run_tvvr(args, d / (out + ".err"));
    BOOST_TEST_REQUIRE(r.status == 0, out << ": " << r.err);
    return r;
}

std::string bytes_of(const fs::path& p) { return tvvr::test::read_all(p); }

// Pixels of `img` that are not the background (0, 0, 0).
int lit(const tvvr::output::png_pixels& img) {
    int n = 0;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const unsigned char* p = img.at(x, y);
            n += (p[0] | p[1] | p[2]) != 0 ? 1 : 0;
        }
    return n;
}

const std::vector<std::string> plain = {"-P", "2", "--format", "png", "--image", "64x64", "--annotate", "none"};

std::vector<std::string> with(std::vector<std::string> a, const std::vector<std::string>& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(look)

BOOST_AUTO_TEST_CASE(nan_opacity_0_makes_a_masked_block_render_like_empty_space) {
    // look/masked_block.nc: a block of _FillValue inside a cube of zeros (transparent under Cool to
    // Warm's ramp, which is 0 at the range's low end); look/zero_block.nc: the block's voxels 0.
    const temp_dir d;
    const auto masked = render(d, fixture("look/masked_block.nc"), "masked", with(plain, {"--tf", "Cool to Warm", "--nan-opacity", "0"}));
    render(d, fixture("look/zero_block.nc"), "zero", with(plain, {"--tf", "Cool to Warm", "--nan-opacity", "0"}));
    BOOST_TEST((bytes_of(d / "masked/frame_0000.png") == bytes_of(d / "zero/frame_0000.png")));
    // 6^3 voxels masked, and the line says they are drawn as empty space.
    BOOST_TEST(masked.err.find("216 voxels were masked (NaN or infinite; fill values are NaN) over 1 frame; drawn in the NaN "
                               "colour 1,1,0 at opacity 0 (the colour map's NanColor, --nan-opacity: as empty space)") !=
                   std::string::npos,
               masked.err);
    // Without it, Cool to Warm's NanColor (yellow, opaque) shows the block.
    const auto yellow = render(d, fixture("look/masked_block.nc"), "yellow", with(plain, {"--tf", "Cool to Warm"}));
    BOOST_TEST((bytes_of(d / "yellow/frame_0000.png") != bytes_of(d / "zero/frame_0000.png")));
    BOOST_TEST(yellow.err.find("drawn in the NaN colour 1,1,0 at opacity 1 (the colour map's NanColor)") != std::string::npos,
               yellow.err);
    const auto img = tvvr::output::read_png(d / "yellow/frame_0000.png");
    const unsigned char* centre = img.at(32, 32);
    BOOST_TEST((centre[0] > 100 && centre[1] > 100 && centre[2] < centre[0] / 2), "centre " << int(centre[0]) << ","
                                                                                         << int(centre[1]) << "," << int(centre[2]));
    // --nan-color over the map's: blue at the centre.
    render(d, fixture("look/masked_block.nc"), "blue", with(plain, {"--tf", "Cool to Warm", "--nan-color", "0,0,1"}));
    const auto blue = tvvr::output::read_png(d / "blue/frame_0000.png");
    BOOST_TEST((blue.at(32, 32)[2] > 100 && blue.at(32, 32)[0] < 40));
    // A map without NanColor (vorticity): transparent, and said so.
    const auto clear = render(d, fixture("look/masked_block.nc"), "clear", plain);
    BOOST_TEST(clear.err.find("they are transparent: the colour map \"vorticity\" has no NanColor") != std::string::npos, clear.err);
}

BOOST_AUTO_TEST_CASE(bad_nan_options_are_refused_with_one_line) {
    const temp_dir d;
    struct bad {
        std::vector<std::string> args;
        int status;
        std::string line;
    };
    for (const bad& b : std::vector<bad>{
             {{"--nan-color", "1,0,2"}, 2, "tvvr: --nan-color 1,0,2: expected R,G,B with each in [0, 1]"},
             {{"--nan-color", "red"}, 2, "tvvr: --nan-color red: expected R,G,B"},
             {{"--nan-opacity", "1.5"}, 2, "tvvr: --nan-opacity 1.5: expected a number in [0, 1]"},
             {{"--nan-opacity", "0.5"}, 1, "tvvr: --nan-opacity 0.5: preset \"vorticity\" has no NanColor"},
             {{"--scale", "log10"}, 2, "tvvr: --scale"},
         }) {
        std::vector<std::string> args = {"render", fixture("look/masked_block.nc"), "-o", (d / "out").string()};
        args.insert(args.end(), b.args.begin(), b.args.end());
        const auto r = run_tvvr(args, d / "err");
        BOOST_TEST_CONTEXT(b.args.front() << " " << b.args.back()) {
            BOOST_TEST(r.status == b.status, r.err);
            BOOST_TEST(r.err.rfind(b.line, 0) == 0, r.err);
            BOOST_TEST(std::count(r.err.begin(), r.err.end(), '\n') == 1, r.err);
            BOOST_TEST(!fs::exists(d / "out"));
        }
    }
}

BOOST_AUTO_TEST_CASE(the_log_scale_shows_a_mass_fraction_of_1e_8_that_the_linear_scale_hides) {
    // look/fraction.nc: 1e-12 everywhere but a ball, 1e-8 in step 0 and 1e-2 in step 1; the range
    // 1e-12 .. 1e-2 puts 1e-8 at 1e-6 of it linearly (opacity 2e-7: nothing in 8 bits), and at 0.4
    // of it in log10.
    const temp_dir d;
    const std::vector<std::string> args = {"-P", "3", "--format", "png", "--image", "64x64", "--annotate", "none", "--tf", "Grayscale"};
    render(d, fixture("look/fraction.nc"), "linear", args);
    render(d, fixture("look/fraction.nc"), "log", with(args, {"--scale", "log"}));
    const auto lin0 = tvvr::output::read_png(d / "linear/frame_0000.png"), log0 = tvvr::output::read_png(d / "log/frame_0000.png");
    const auto lin1 = tvvr::output::read_png(d / "linear/frame_0001.png"), log1 = tvvr::output::read_png(d / "log/frame_0001.png");
    BOOST_TEST(lit(lin0) == 0);    // linear: the 1e-8 ball is not there
    BOOST_TEST(lit(log0) > 300);   // log: a disc of radius 4 voxels seen at 64x64 covers ~ 500 pixels
    BOOST_TEST(log0.at(32, 32)[0] > 0);
    BOOST_TEST(lit(lin1) > 300);   // the 1e-2 ball: both show it
    BOOST_TEST(lit(log1) > 300);
    // The 1e-12 background sits at the bottom of both scales: clear either way.
    BOOST_TEST(log0.at(1, 1)[0] == 0);
}

BOOST_AUTO_TEST_CASE(a_log_scale_frame_split_into_bricks_equals_the_single_node_frame) {
    const temp_dir d;
    const std::vector<std::string> args = {"--format", "exr", "--image", "48x40", "--ert", "1", "--scale", "log", "--tf", "Inferno",
                                           "--orbit", "30"};
    render(d, fixture("look/fraction.nc"), "p1", with(args, {"-P", "1"}));
    render(d, fixture("look/fraction.nc"), "p3", with(args, {"-P", "3"}));
    for (const char* f : {"frame_0000.exr", "frame_0001.exr"}) {
        const auto a = tvvr::output::read_exr(d / "p1" / f), b = tvvr::output::read_exr(d / "p3" / f);
        BOOST_TEST_REQUIRE(a.image.rgba.size() == b.image.rgba.size());
        float worst = 0, sum = 0;
        for (std::size_t i = 0; i < a.image.rgba.size(); ++i) {
            worst = std::max(worst, std::abs(a.image.rgba[i] - b.image.rgba[i]));
            sum += a.image.rgba[i];
        }
        BOOST_TEST(sum > 1.0f, f);             // something is drawn
        BOOST_TEST(worst <= 1e-3f, f << ": largest difference " << worst);  // half floats: within one step
    }
}

BOOST_AUTO_TEST_CASE(a_range_that_is_not_positive_is_refused_on_the_log_scale_and_values_at_or_below_0_are_masked) {
    // look/fraction_zero.nc: fraction.nc's step 0 with its plane z = 0 set to 0 (256 voxels).
    const temp_dir d;
    const auto r = run_tvvr({"render", fixture("look/fraction_zero.nc"), "-o", (d / "out").string(), "--scale", "log"}, d / "err");
    BOOST_TEST(r.status == 1);
    BOOST_TEST(r.err == "tvvr: --scale log: the value range 0 .. 1e-08 is not positive, and log10 needs values above 0; give "
                        "--range LO,HI with 0 < LO < HI (voxels <= 0 are then masked, drawn as NaN)\n");
    BOOST_TEST(!fs::exists(d / "out"));
    const std::vector<std::string> args = with(plain, {"--scale", "log", "--range", "1e-12,1e-2", "--tf", "Cool to Warm", "--nan-opacity", "0"});
    const auto ok = render(d, fixture("look/fraction_zero.nc"), "ok", args);
    BOOST_TEST(ok.err.find("256 voxels were masked (NaN, infinite or <= 0 on the log scale; fill values are NaN)") != std::string::npos,
               ok.err);
    BOOST_TEST(ok.err.find("clipped") == std::string::npos, ok.err);  // masked, not clipped
    // Masked and drawn as empty space, the plane is what fraction.nc's step 0 has there: 1e-12,
    // the bottom of the range, clear under Cool to Warm's ramp (and so are the planes next to it).
    render(d, fixture("look/fraction.nc"), "ref", with(args, {"--steps", "0:0"}));
    BOOST_TEST((bytes_of(d / "ok/frame_0000.png") == bytes_of(d / "ref/frame_0000.png")));
    BOOST_TEST(lit(tvvr::output::read_png(d / "ok/frame_0000.png")) > 300);
}

BOOST_AUTO_TEST_CASE(the_legend_caption_is_the_arrays_name_component_and_units_as_rendered) {
    // Rendered with the caption the file gives and with --legend-title set to the caption
    // expected: the same bytes; with another title: different ones.
    const temp_dir d;
    struct captioned {
        std::vector<std::string> input;
        std::string caption, other;
    };
    int k = 0;
    for (const captioned& c : std::vector<captioned>{
             {{fixture("look/temperature.nc")}, "T (K)", "T"},
             {{fixture("vti/multi.vti"), "--var", "velocity:magnitude"}, "velocity Magnitude", "velocity"},
             {{fixture("vti/multi.vti"), "--var", "velocity:1"}, "velocity Y", "velocity 1"},
             {{fixture("look/fields.h5")}, "density (kg/m^3)", "/fields/density"},
         }) {
        BOOST_TEST_CONTEXT(c.caption) {
            const std::string tag = std::to_string(k++);
            std::vector<std::string> rest(c.input.begin() + 1, c.input.end());
            const std::vector<std::string> args = with(rest, {"--format", "png", "--image", "160x120", "--annotate", "legend",
                                                              "--steps", "0:0"});
            render(d, c.input.front(), "file" + tag, args);
            render(d, c.input.front(), "same" + tag, with(args, {"--legend-title", c.caption}));
            render(d, c.input.front(), "other" + tag, with(args, {"--legend-title", c.other}));
            const std::string file = bytes_of(d / ("file" + tag) / "frame_0000.png");
            BOOST_TEST((file == bytes_of(d / ("same" + tag) / "frame_0000.png")));
            BOOST_TEST((file != bytes_of(d / ("other" + tag) / "frame_0000.png")));
        }
    }
}

BOOST_AUTO_TEST_CASE(the_time_label_carries_the_time_units_and_the_options_change_them) {
    // look/temperature.nc: times 0 and 0.0004 in "seconds since 2020-01-01 00:00:00".
    const temp_dir d;
    auto label = [&](const std::string& out, std::vector<std::string> extra) {
        render(d, fixture("look/temperature.nc"), out, with({"--format", "exr", "--image", "16x16"}, extra));
        return tvvr::output::read_exr(d / out / "frame_0001.exr").attributes.time_label;
    };
    BOOST_TEST(label("auto", {}) == "t = 0.40 ms");
    BOOST_TEST(label("us", {"--time-units", "us"}) == "t = 400.00 us");
    BOOST_TEST(label("s", {"--time-units", "s", "--time-format", "time %.1e"}) == "time 4.0e-04 s");
    BOOST_TEST(label("none", {"--time-units", "none"}) == "t = 4.000e-04");
    // Refused with one line, exit 2: a format that is not one conversion of a number, units tvvr
    // cannot convert to, and either option where the series has no times.
    struct bad {
        std::string input;
        std::vector<std::string> args;
        std::string line;
    };
    for (const bad& b : std::vector<bad>{
             {fixture("look/temperature.nc"), {"--time-format", "%s"}, "tvvr: --time-format %s: expected printf-style text"},
             {fixture("look/temperature.nc"), {"--time-units", "furlong"}, "tvvr: --time-units furlong: cannot convert the series' times from \"seconds since 2020-01-01 00:00:00\""},
             {fixture("look/masked_block.nc"), {"--time-format", "%.1f"}, "tvvr: --time-format %.1f: the series has no physical times"},
         }) {
        std::vector<std::string> args = {"render", b.input, "-o", (d / "bad").string()};
        args.insert(args.end(), b.args.begin(), b.args.end());
        const auto r = run_tvvr(args, d / "err");
        BOOST_TEST_CONTEXT(b.args.back()) {
            BOOST_TEST(r.status == 2, r.err);
            BOOST_TEST(r.err.rfind(b.line, 0) == 0, r.err);
            BOOST_TEST(std::count(r.err.begin(), r.err.end(), '\n') == 1, r.err);
            BOOST_TEST(!fs::exists(d / "bad"));
        }
    }
}

BOOST_AUTO_TEST_CASE(a_vtk_range_max_that_is_the_float_voxel_rounded_to_11_digits_clips_nothing) {
    // vti/multi.vti (written by VTK): velocity's RangeMax="18.064986853", its largest magnitude as
    // a float is 18.0649872. Compared in double that voxel was "clipped".
    const temp_dir d;
    const auto r = run_tvvr({"render", fixture("vti/multi.vti"), "--var", "velocity:magnitude", "-o", (d / "a").string(), "--image",
                             "16x16", "--no-output"},
                            d / "err", {}, {});
    BOOST_TEST(r.status == 0, r.err);
    BOOST_TEST(r.err.find("clipped") == std::string::npos, r.err);
    // A range that does clip names how many voxels.
    const auto c = run_tvvr({"render", fixture("vti/multi.vti"), "--var", "velocity:magnitude", "-o", (d / "b").string(), "--image",
                             "16x16", "--no-output", "--range", "0,18"},
                            d / "err");
    BOOST_TEST(c.status == 0, c.err);
    BOOST_TEST(c.err.find("(1) lie outside the range 0 .. 18 (from --range) and were clipped to its ends") != std::string::npos, c.err);
}

BOOST_AUTO_TEST_CASE(the_look_options_are_the_runs_settings_so_frames_of_another_look_are_not_resumed) {
    // They change pixels: the output directory's manifest records them, and a run with another
    // scale, NaN colour or caption is another run there.
    const temp_dir d;
    const std::string out = (d / "o").string();
    render(d, fixture("look/fraction.nc"), "o", {"--image", "16x16", "--scale", "log", "--nan-color", "0,0,1"});
    for (const auto& other : std::vector<std::vector<std::string>>{
             {"--nan-color", "0,0,1"}, {"--scale", "log"}, {"--scale", "log", "--nan-color", "0,1,1"},
             {"--scale", "log", "--nan-color", "0,0,1", "--legend-title", "OH"}}) {
        std::vector<std::string> args = {"render", fixture("look/fraction.nc"), "-o", out, "--image", "16x16", "--resume", "-q"};
        args.insert(args.end(), other.begin(), other.end());
        const auto r = run_tvvr(args, d / "err");
        BOOST_TEST(r.status == 1, r.err);
        BOOST_TEST(r.err.find("of another run") != std::string::npos, r.err);
    }
    // The same options resume: every frame is there.
    const auto same = run_tvvr({"render", fixture("look/fraction.nc"), "-o", out, "--image", "16x16", "--resume", "--scale", "log",
                                "--nan-color", "0,0,1"},
                               d / "err", {}, {});
    BOOST_TEST(same.status == 0, same.err);
}

BOOST_AUTO_TEST_SUITE_END()
