// The camera's conventions (focus, view up, roll, zoom) against VTK's camera, and camera paths:
// keyframes are met exactly, values between them are smooth, --orbit is a two-keyframe path.
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "common/error.hpp"
#include "render/camera.hpp"
#include "render/camera_path.hpp"

using namespace tvvr;
using namespace tvvr::render;
namespace tt = boost::test_tools;

namespace {

struct temp_file {
    std::filesystem::path path;
    explicit temp_file(const std::string& text) {
        path = std::filesystem::temp_directory_path() / ("tvvr-path-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + ".json");
        std::ofstream(path) << text;
    }
    ~temp_file() { std::filesystem::remove(path); }
    static inline int counter = 0;
};

vec3 unit(vec3 v) {
    const double n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    return {v[0] / n, v[1] / n, v[2] / n};
}

bool names(const tvvr::error& e, const std::string& what) { return std::string(e.what()).find(what) != std::string::npos; }

}  // namespace

BOOST_AUTO_TEST_SUITE(camera_paths)

BOOST_AUTO_TEST_CASE(focus_distance_and_roll_place_the_camera_as_vtk_does) {
    // VTK 9.1: focal point (1, 2, 3), position focus + 10 (cos 20 cos 30, cos 20 sin 30, sin 20),
    // view up z, OrthogonalizeViewUp, Roll(25): view up (-0.47976, 0.21101, 0.85165).
    camera_params p;
    p.azimuth_deg = 30;
    p.elevation_deg = 20;
    p.focus = std::array<double, 3>{1, 2, 3};
    p.roll_deg = 25;
    const dims3 d{11, 11, 11};  // unit spacing: voxel space is world space; diagonal 10 sqrt 3
    p.distance = 10 / std::sqrt(300.0);
    const camera c = make_camera(p, d, {1, 1, 1}, 0);
    const double az = 30 * M_PI / 180, el = 20 * M_PI / 180;
    BOOST_TEST(c.eye[0] == 1 + 10 * std::cos(el) * std::cos(az), tt::tolerance(1e-9));
    BOOST_TEST(c.eye[1] == 2 + 10 * std::cos(el) * std::sin(az), tt::tolerance(1e-9));
    BOOST_TEST(c.eye[2] == 3 + 10 * std::sin(el), tt::tolerance(1e-9));
    const vec3 up = unit({-c.pixel_dy[0], -c.pixel_dy[1], -c.pixel_dy[2]});  // one pixel up
    BOOST_TEST(up[0] == -0.4797558050656603, tt::tolerance(1e-9));
    BOOST_TEST(up[1] == 0.21101039116094453, tt::tolerance(1e-9));
    BOOST_TEST(up[2] == 0.8516507396391466, tt::tolerance(1e-9));
}

BOOST_AUTO_TEST_CASE(zoom_divides_the_view_angle_and_the_ortho_height) {
    camera_params p;
    const dims3 d{16, 16, 16};
    const camera a = make_camera(p, d, {1, 1, 1}, 0);
    p.zoom = 2;
    const camera b = make_camera(p, d, {1, 1, 1}, 0);
    auto len = [](vec3 v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); };
    BOOST_TEST(len(b.pixel_dx) / len(a.pixel_dx) == std::tan(7.5 * M_PI / 180) / std::tan(15 * M_PI / 180), tt::tolerance(1e-9));
    p.ortho = true;
    const camera o2 = make_camera(p, d, {1, 1, 1}, 0);
    p.zoom = 1;
    const camera o1 = make_camera(p, d, {1, 1, 1}, 0);
    BOOST_TEST(len(o2.pixel_dx) / len(o1.pixel_dx) == 0.5, tt::tolerance(1e-12));
}

BOOST_AUTO_TEST_CASE(a_view_up_along_the_view_direction_falls_back_and_a_zero_up_is_refused) {
    camera_params p;
    p.elevation_deg = 0;
    p.azimuth_deg = 0;
    p.up = {1, 0, 0};  // along the view: falls back to +y
    const camera c = make_camera(p, {8, 8, 8}, {1, 1, 1}, 0);
    BOOST_TEST(std::isfinite(c.pixel_dy[0]));
    BOOST_TEST(c.pixel_dy[1] < 0);  // one pixel down is -y
    p.up = {0, 0, 0};
    BOOST_CHECK_THROW(make_camera(p, {8, 8, 8}, {1, 1, 1}, 0), tvvr::error);
}

BOOST_AUTO_TEST_CASE(the_spline_meets_every_keyframe_and_is_smooth_between) {
    const std::vector<double> x{0, 3, 4, 10}, v{0, 90, 100, 360};
    for (std::size_t i = 0; i < x.size(); ++i) BOOST_TEST(spline(x, v, x[i]) == v[i], tt::tolerance(1e-12));
    // Continuous value and slope at the inner keyframes: one-sided differences agree.
    for (double k : {3.0, 4.0}) {
        const double h = 1e-6;
        BOOST_TEST(spline(x, v, k - h) == spline(x, v, k + h), tt::tolerance(1e-5));
        const double left = (spline(x, v, k) - spline(x, v, k - h)) / h, right = (spline(x, v, k + h) - spline(x, v, k)) / h;
        BOOST_TEST(left == right, tt::tolerance(1e-3));
    }
    // Outside the keyframes the end values hold; two keyframes make a straight line.
    BOOST_TEST(spline(x, v, -5) == 0.0);
    BOOST_TEST(spline(x, v, 50) == 360.0);
    BOOST_TEST(spline({2, 6}, {10, 30}, 3) == 15.0, tt::tolerance(1e-12));
}

BOOST_AUTO_TEST_CASE(orbit_is_a_path_that_turns_the_azimuth_by_its_rate_per_frame) {
    camera_params base;
    base.azimuth_deg = 10;
    const camera_path p = orbit_path(base, 7, 31);
    for (int f : {0, 1, 5, 30, 31}) BOOST_TEST(camera_at(p, base, f).azimuth_deg == 10 + 7.0 * f, tt::tolerance(1e-9));
}

BOOST_AUTO_TEST_CASE(a_path_file_sets_only_what_its_keyframes_name) {
    const temp_file f(R"({"keyframes": [
        {"frame": 0, "azimuth": 0, "elevation": 10},
        {"frame": 4, "azimuth": 90, "zoom": 2, "focus": [1, 2, 3]},
        {"frame": 8, "azimuth": 180, "elevation": 40, "roll": 15}]})");
    const camera_path p = load_camera_path(f.path.string());
    BOOST_TEST(!p.by_time);
    camera_params base;
    base.distance = 1.5;
    const camera_params at4 = camera_at(p, base, 4);
    BOOST_TEST(at4.azimuth_deg == 90.0, tt::tolerance(1e-12));
    BOOST_TEST(at4.zoom == 2.0);
    BOOST_TEST(at4.distance == 1.5);  // no keyframe names it: the command line's value
    BOOST_TEST((*at4.focus)[1] == 2.0);
    BOOST_TEST(at4.elevation_deg == 25.0, tt::tolerance(1e-12));  // on the line from 10 to 40
    BOOST_TEST(camera_at(p, base, 8).roll_deg == 15.0);
    BOOST_TEST(camera_at(p, base, 2).roll_deg == 15.0);  // one keyframe: constant
}

BOOST_AUTO_TEST_CASE(bad_paths_are_one_clear_error_naming_the_file) {
    const temp_file mixed(R"([{"frame": 0, "azimuth": 0}, {"time": 1.5, "azimuth": 10}])");
    BOOST_CHECK_EXCEPTION(load_camera_path(mixed.path.string()), tvvr::error,
                          [&](const tvvr::error& e) { return names(e, mixed.path.string()) && names(e, "mixes"); });
    const temp_file order(R"([{"frame": 4, "azimuth": 0}, {"frame": 2, "azimuth": 10}])");
    BOOST_CHECK_EXCEPTION(load_camera_path(order.path.string()), tvvr::error, [](const tvvr::error& e) { return names(e, "not after"); });
    const temp_file unknown(R"([{"frame": 0, "azimut": 0}])");
    BOOST_CHECK_EXCEPTION(load_camera_path(unknown.path.string()), tvvr::error, [](const tvvr::error& e) { return names(e, "\"azimut\""); });
    const temp_file tf(R"([{"frame": 0, "tf": 3}])");
    BOOST_CHECK_EXCEPTION(load_camera_path(tf.path.string()), tvvr::error, [](const tvvr::error& e) { return names(e, "\"tf\" is not"); });
    const temp_file scale(R"([{"frame": 0, "opacity_scale": -1}])");
    BOOST_CHECK_EXCEPTION(load_camera_path(scale.path.string()), tvvr::error, [](const tvvr::error& e) { return names(e, "must not be negative"); });
    const temp_file neither(R"([{"azimuth": 0}])");
    BOOST_CHECK_EXCEPTION(load_camera_path(neither.path.string()), tvvr::error, [](const tvvr::error& e) { return names(e, "exactly one of"); });
}

BOOST_AUTO_TEST_CASE(a_keyframe_may_set_the_transfer_function_and_the_opacity_scale) {
    const temp_file f(R"([{"frame": 0, "tf": "Jet", "opacity_scale": 0.5}, {"frame": 4, "azimuth": 20}])");
    const camera_path p = load_camera_path(f.path.string());
    BOOST_TEST(p.changes_tf());
    BOOST_TEST(*p.keys[0].tf == "Jet");
    BOOST_TEST(*p.keys[0].opacity_scale == 0.5);
    BOOST_TEST(!p.keys[1].tf.has_value());
    BOOST_TEST(!orbit_path({}, 5, 10).changes_tf());
}

BOOST_AUTO_TEST_CASE(time_keyframes_land_between_the_steps_whose_times_bracket_them) {
    camera_path p;
    p.by_time = true;
    for (double t : {1.0, 2.5, 4.0, 10.0}) p.keys.push_back({.at = t});
    const camera_path q = place_on_steps(p, {1.0, 2.0, 4.0, 10.0}, "path.json");
    BOOST_TEST(!q.by_time);
    BOOST_TEST(q.keys[0].at == 0.0);
    BOOST_TEST(q.keys[1].at == 1.25);  // a quarter of the way from t = 2 (step 1) to t = 4 (step 2)
    BOOST_TEST(q.keys[2].at == 2.0);
    BOOST_TEST(q.keys[3].at == 3.0);
    BOOST_CHECK_EXCEPTION(place_on_steps(p, {1.0, 2.0, 4.0}, "path.json"), tvvr::error,
                          [](const tvvr::error& e) { return names(e, "path.json: keyframe 3 (\"time\": 10): outside the series' times 1 .. 4"); });
    BOOST_CHECK_EXCEPTION(place_on_steps(p, {}, "path.json"), tvvr::error,
                          [](const tvvr::error& e) { return names(e, "keyframe 0 (\"time\": 1): the series has no physical times"); });
}

BOOST_AUTO_TEST_SUITE_END()
