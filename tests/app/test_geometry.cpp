// Per-step geometry and the series rules of directories through the real binary (issue 27):
// each step is drawn where its world box is with the camera fixed in world space, --focus is a
// world point, --spacing/--origin set the geometry, a directory holding a collection opens it,
// and --on-error skip leaves out a file cut short when it is opened. Fixtures:
// tests/data/formats/make_geometry.py (netCDF4, and copies of VTK-written files).
#include <boost/test/unit_test.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "output/frame.hpp"
#include "support/files.hpp"
#include "support/spawn.hpp"
#include "support/temp_dir.hpp"

namespace {
namespace fs = std::filesystem;
using tvvr::test::snapshot;
using tvvr::test::temp_dir;
using tvvr::testing::run_tvvr;

// run_tvvr with stdout kept too (the summary lines, tvvr info).
tvvr::testing::child_result run_with_out(const std::vector<std::string>& args, const temp_dir& d, const std::string& name) {
    return tvvr::testing::run_program(tvvr::testing::tvvr_binary().string(), args, d / (name + ".err"), d / (name + ".out"));
}

std::string source(const std::string& rel) {
    const char* s = std::getenv("TVVR_SOURCE_DIR");
    BOOST_TEST_REQUIRE(s != nullptr);
    return (fs::path(s) / "tests/data" / rel).string();
}

// The columns and rows an EXR frame covers (alpha above 0.02): [lo, hi] each, or nothing.
struct cover {
    int x0 = 1 << 30, x1 = -1, y0 = 1 << 30, y1 = -1;
    bool empty() const { return x1 < 0; }
    int width() const { return x1 - x0 + 1; }
    int height() const { return y1 - y0 + 1; }
};
cover cover_of(const fs::path& exr) {
    const auto f = tvvr::output::read_exr(exr);
    cover c;
    for (int y = 0; y < f.image.height; ++y)
        for (int x = 0; x < f.image.width; ++x)
            if (f.image.rgba[(static_cast<std::size_t>(y) * static_cast<std::size_t>(f.image.width) + static_cast<std::size_t>(x)) * 4 + 3] > 0.02f) {
                c.x0 = std::min(c.x0, x);
                c.x1 = std::max(c.x1, x);
                c.y0 = std::min(c.y0, y);
                c.y1 = std::max(c.y1, y);
            }
    return c;
}

// Renders `args` into d/out (EXR, no annotations, orthographic from -x: the image shows y across
// and z up, zoomed out so that a box twice the first step's fits); requires success.
void render(const temp_dir& d, const std::string& out, std::vector<std::string> args) {
    std::vector<std::string> a = {"render"};
    a.insert(a.end(), args.begin(), args.end());
    for (const char* x : {"-q", "--format", "exr", "--annotate", "none", "--image", "96x96", "--ortho", "--azimuth", "0",
                          "--elevation", "0", "--shading", "off", "--zoom", "0.5"})
        a.emplace_back(x);
    a.insert(a.end(), {"-o", (d / out).string()});
    const auto r = run_tvvr(a, d / (out + ".err"));
    BOOST_TEST_REQUIRE(r.status == 0, r.err);
}

// The largest difference of any channel of any pixel between two EXR frames.
float largest_difference(const fs::path& a, const fs::path& b) {
    const auto fa = tvvr::output::read_exr(a), fb = tvvr::output::read_exr(b);
    BOOST_TEST_REQUIRE(fa.image.rgba.size() == fb.image.rgba.size());
    float m = 0;
    for (std::size_t i = 0; i < fa.image.rgba.size(); ++i) m = std::max(m, std::abs(fa.image.rgba[i] - fb.image.rgba[i]));
    return m;
}

}  // namespace

BOOST_AUTO_TEST_CASE(a_step_with_doubled_spacing_shows_a_volume_twice_as_wide_from_the_same_corner) {
    // geometry/spacing: the same values; step 1's spacing is 2 (origin 0 for both). The camera is
    // fixed on step 0's world box, so step 1's box covers twice the pixels from the same corner.
    temp_dir d;
    render(d, "run", {source("formats/geometry/spacing")});
    const cover a = cover_of(d / "run" / "frame_0000.exr"), b = cover_of(d / "run" / "frame_0001.exr");
    BOOST_TEST_REQUIRE(!a.empty());
    BOOST_TEST_REQUIRE(!b.empty());
    BOOST_TEST_MESSAGE("step 0 " << a.x0 << ".." << a.x1 << " x " << a.y0 << ".." << a.y1 << ", step 1 " << b.x0 << ".."
                                 << b.x1 << " x " << b.y0 << ".." << b.y1);
    // Twice the world extent: twice the pixels, to a pixel's rounding at each edge.
    BOOST_TEST(std::abs(b.width() - 2 * a.width()) <= 2, a.width() << " then " << b.width());
    BOOST_TEST(std::abs(b.height() - 2 * a.height()) <= 2, a.height() << " then " << b.height());
    // The origin (voxel 0) stays where it was: y grows to one side of the image, z upwards.
    BOOST_TEST((std::abs(b.x0 - a.x0) <= 1 || std::abs(b.x1 - a.x1) <= 1));
    BOOST_TEST(std::abs(b.y1 - a.y1) <= 1, "the bottom (z = 0) moved: " << a.y1 << " then " << b.y1);
    // The first step's frame is the one that step renders alone.
    render(d, "alone", {source("formats/geometry/spacing/step_0.nc")});
    BOOST_TEST((snapshot(d / "alone").at("frame_0000.exr") == snapshot(d / "run").at("frame_0000.exr")));
}

BOOST_AUTO_TEST_CASE(a_step_whose_origin_moves_is_drawn_shifted_and_partitioned_equals_single_node) {
    // geometry/moved: step 1's origin is 4 further along y (a tenth of 96 pixels per voxel or so).
    temp_dir d;
    render(d, "one", {source("formats/geometry/moved"), "-P", "1"});
    const cover a = cover_of(d / "one" / "frame_0000.exr"), b = cover_of(d / "one" / "frame_0001.exr");
    BOOST_TEST_REQUIRE(!a.empty());
    BOOST_TEST(std::abs(b.width() - a.width()) <= 1);
    BOOST_TEST(b.height() == a.height());
    BOOST_TEST(std::abs(b.x0 - a.x0) >= 4, "not shifted: " << a.x0 << " then " << b.x0);
    BOOST_TEST(b.y0 == a.y0);
    // Partitioned into bricks (4 nodes) and slices, the frames of the single node.
    for (const char* dist : {"bricks", "slices"}) {
        render(d, std::string("four_") + dist, {source("formats/geometry/moved"), "-P", "4", "--distribution", dist});
        for (const char* f : {"frame_0000.exr", "frame_0001.exr"})
            BOOST_TEST(largest_difference(d / "one" / f, d / (std::string("four_") + dist) / f) < 2e-3f, dist << " " << f);
    }
}

BOOST_AUTO_TEST_CASE(focus_is_a_world_point_origin_included) {
    // geometry/origin.nc: origin (10, -3, 2), spacing (0.5, 1, 2), 12x10x8: its world centre is
    // (10 + 5.5 * 0.5, -3 + 4.5, 2 + 7) = (12.75, 1.5, 9). --focus there is the default view.
    temp_dir d;
    render(d, "default", {source("formats/geometry/origin.nc")});
    render(d, "focus", {source("formats/geometry/origin.nc"), "--focus", "12.75,1.5,9"});
    BOOST_TEST((snapshot(d / "default").at("frame_0000.exr") == snapshot(d / "focus").at("frame_0000.exr")));
    // The voxel-index focus (without the origin) looks elsewhere.
    render(d, "index", {source("formats/geometry/origin.nc"), "--focus", "2.75,4.5,7"});
    BOOST_TEST((snapshot(d / "default").at("frame_0000.exr") != snapshot(d / "index").at("frame_0000.exr")));
    // A camera path's focus is the same world point.
    {
        std::ofstream p(d / "path.json");
        p << R"({"keyframes": [{"frame": 0, "azimuth": 0, "elevation": 0, "focus": [12.75, 1.5, 9]}]})";
    }
    render(d, "path", {source("formats/geometry/origin.nc"), "--camera-path", (d / "path.json").string()});
    BOOST_TEST(largest_difference(d / "default" / "frame_0000.exr", d / "path" / "frame_0000.exr") == 0.0f);
}

BOOST_AUTO_TEST_CASE(spacing_and_origin_options_give_a_raw_file_the_geometry_of_the_same_data_in_netcdf) {
    // The raw bytes of geometry/origin.nc's values with --spacing and --origin render its frame.
    temp_dir d;
    // The values are make_fixtures.py's float field step 0, which ref/float_0.nrrd holds raw.
    const std::string nrrd = snapshot(fs::path(source("formats/ref"))).at("float_0.nrrd");
    const std::size_t bytes = 12 * 10 * 8 * 4;
    BOOST_TEST_REQUIRE(nrrd.size() > bytes);
    {
        std::ofstream raw(d / "v_12x10x8_float32.raw", std::ios::binary);
        raw << nrrd.substr(nrrd.size() - bytes);
    }
    render(d, "nc", {source("formats/geometry/origin.nc")});
    render(d, "raw", {(d / "v_12x10x8_float32.raw").string(), "--spacing", "0.5,1,2", "--origin", "10,-3,2"});
    BOOST_TEST(largest_difference(d / "nc" / "frame_0000.exr", d / "raw" / "frame_0000.exr") == 0.0f);
    // As an override of a file's own geometry, noted in the summary; info shows it.
    const auto r = run_with_out({"render", source("formats/geometry/origin.nc"), "-o", (d / "over").string(), "--image", "32x32",
                                 "--spacing", "1,1,1", "--origin", "0,0,0"},
                                d, "over");
    BOOST_TEST_REQUIRE(r.status == 0, r.err);
    BOOST_TEST(r.out.find("geometry: spacing 1 1 1, origin 0 0 0 for every step") != std::string::npos, r.out);
    const auto i = run_with_out({"info", source("formats/geometry/origin.nc"), "--spacing", "2,2,2"}, d, "i");
    BOOST_TEST_REQUIRE(i.status == 0, i.err);
    BOOST_TEST(i.out.find("spacing:  2 2 2\n") != std::string::npos, i.out);
    BOOST_TEST(i.out.find("origin:   10 -3 2\n") != std::string::npos, i.out);
}

BOOST_AUTO_TEST_CASE(a_directory_holding_one_pvd_and_its_files_renders_the_collection) {
    temp_dir d;
    render(d, "dir", {source("formats/pvd_dir")});
    render(d, "pvd", {source("formats/pvd_dir/flow.pvd")});
    const auto a = snapshot(d / "dir"), b = snapshot(d / "pvd");
    for (const char* f : {"frame_0000.exr", "frame_0001.exr", "frame_0002.exr"}) {
        BOOST_TEST_REQUIRE(a.count(f) == 1);
        BOOST_TEST((a.at(f) == b.at(f)), f);
    }
}

BOOST_AUTO_TEST_CASE(on_error_skip_leaves_out_a_step_cut_short_at_open_and_renders_the_others) {
    // A simulation still writing: its last NRRD has its header and half its values.
    temp_dir d;
    const auto s = run_tvvr({"synth", "-o", (d / "in").string(), "--steps", "3", "--size", "12"}, d / "synth.err");
    BOOST_TEST_REQUIRE(s.status == 0, s.err);
    const fs::path last = d / "in" / "synth_002.nrrd";
    fs::resize_file(last, fs::file_size(last) - 12 * 12 * 12 * 2);
    const auto stop = run_tvvr({"render", (d / "in").string(), "-o", (d / "stop").string(), "-q"}, d / "stop.err");
    BOOST_TEST(stop.status == 1);
    BOOST_TEST(stop.err.find("synth_002.nrrd") != std::string::npos, stop.err);
    BOOST_TEST(!fs::exists(d / "stop"));
    const auto skip = run_tvvr({"render", (d / "in").string(), "-o", (d / "skip").string(), "-q", "--on-error", "skip",
                                "--format", "exr", "--image", "32x32"},
                               d / "skip.err");
    BOOST_TEST_REQUIRE(skip.status == 0, skip.err);
    BOOST_TEST(std::count(skip.err.begin(), skip.err.end(), '\n') == 1, skip.err);
    BOOST_TEST(skip.err.find("tvvr: skipped at open: ") == 0, skip.err);
    BOOST_TEST(skip.err.find("synth_002.nrrd") != std::string::npos, skip.err);
    // The frames of the two whole steps alone.
    const auto ref = run_tvvr({"render", (d / "in" / "synth_00[01].nrrd").string(), "-o", (d / "ref").string(), "-q",
                               "--format", "exr", "--image", "32x32"},
                              d / "ref.err");
    BOOST_TEST_REQUIRE(ref.status == 0, ref.err);
    const auto a = snapshot(d / "skip"), b = snapshot(d / "ref");
    BOOST_TEST(a.count("frame_0002.exr") == 0);
    for (const char* f : {"frame_0000.exr", "frame_0001.exr"}) {
        BOOST_TEST_REQUIRE(a.count(f) == 1);
        BOOST_TEST((a.at(f) == b.at(f)), f);
    }
}

BOOST_AUTO_TEST_CASE(frames_between_steps_of_different_grids_are_refused_not_blended) {
    temp_dir d;
    const auto r = run_tvvr({"render", source("formats/geometry/spacing"), "-o", (d / "out").string(), "--frames", "5"},
                            d / "err");
    BOOST_TEST(r.status == 1);
    BOOST_TEST(r.err.find("whose spacing or origin differ") != std::string::npos, r.err);
    BOOST_TEST(std::count(r.err.begin(), r.err.end(), '\n') == 1, r.err);
    BOOST_TEST(!fs::exists(d / "out"));
    const auto n = run_tvvr({"render", source("formats/geometry/spacing"), "-o", (d / "near").string(), "--frames", "5",
                             "--time-interpolation", "nearest", "-q", "--image", "16x16"},
                            d / "err");
    BOOST_TEST(n.status == 0, n.err);
}

BOOST_AUTO_TEST_CASE(info_lists_every_array_with_type_components_units_and_range) {
    temp_dir d;
    // Two arrays: the one read, and the other with the range that reading it gives.
    const auto i = run_with_out({"info", source("formats/legacy/two_arrays.vtk")}, d, "two");
    BOOST_TEST_REQUIRE(i.status == 0, i.err);
    const auto rho = run_with_out({"info", source("formats/legacy/two_arrays.vtk"), "--var", "rho"}, d, "rho");
    BOOST_TEST_REQUIRE(rho.status == 0, rho.err);
    const auto range_line = rho.out.substr(rho.out.find("range:    ") + 10);
    const std::string rho_range = range_line.substr(0, range_line.find('\n'));  // "0 .. 7.375 (from scan of all 1 steps)"
    const std::string rho_span = rho_range.substr(0, rho_range.find(" (from"));
    BOOST_TEST(i.out.find("arrays:   2\n") != std::string::npos, i.out);
    BOOST_TEST(i.out.find("  pressure (read): float, 1 component, range ") != std::string::npos, i.out);
    BOOST_TEST(i.out.find("  rho: float, 1 component, range " + rho_span + " (from scan)\n") != std::string::npos,
               i.out << " lacks rho's " << rho_span);
    // NetCDF: the variable's units attribute and its dimensions.
    const auto nc = run_with_out({"info", source("formats/geometry/origin.nc")}, d, "nc");
    BOOST_TEST_REQUIRE(nc.status == 0, nc.err);
    BOOST_TEST(nc.out.find("  density (read): float, 1 component, units kg m-3, range ") != std::string::npos, nc.out);
    BOOST_TEST(nc.out.find(", z=8,y=10,x=12\n") != std::string::npos, nc.out);
    // Several variables and no --var: info describes the first and lists both (render refuses,
    // naming them); the other's range is its own, as info --var gives it.
    const auto two = run_with_out({"info", source("formats/netcdf/classic_4d.nc")}, d, "two_nc");
    BOOST_TEST_REQUIRE(two.status == 0, two.err);
    BOOST_TEST(two.out.find("variable: temp (the first of those listed below; --var chooses)\n") != std::string::npos, two.out);
    BOOST_TEST(two.out.find("arrays:   2\n") != std::string::npos, two.out);
    BOOST_TEST(two.out.find("  temp (read): float, 1 component, range ") != std::string::npos, two.out);
    BOOST_TEST(two.out.find("  salt: float, 1 component, range ") != std::string::npos, two.out);
    const auto salt = run_with_out({"info", source("formats/netcdf/classic_4d.nc"), "--var", "salt"}, d, "salt");
    BOOST_TEST_REQUIRE(salt.status == 0, salt.err);
    BOOST_TEST(salt.out.find("variable: salt\n") != std::string::npos, salt.out);
    BOOST_TEST(salt.out.find("  salt (read): float") != std::string::npos, salt.out);
    const auto refused = run_tvvr({"render", source("formats/netcdf/classic_4d.nc"), "--no-output"}, d / "err");
    BOOST_TEST(refused.status == 1);
    BOOST_TEST(refused.err.find("give the variable with --var NAME") != std::string::npos, refused.err);
    // A format of one unnamed volume says so.
    const auto nrrd = run_with_out({"info", source("formats/ref/float_0.nrrd")}, d, "nrrd");
    BOOST_TEST_REQUIRE(nrrd.status == 0, nrrd.err);
    BOOST_TEST(nrrd.out.find("arrays:   one unnamed volume (NRRD holds no named arrays)\n") != std::string::npos, nrrd.out);
}
