// The ray caster against analytic answers: a uniform cube seen along an axis.
#include <boost/test/unit_test.hpp>

#include <cmath>

#include "render/raycast.hpp"
#include "render/testing_fields.hpp"

using namespace tvvr;
using namespace tvvr::render;

namespace {

transfer_function constant_tf(double r, double g, double b, double a) {
    transfer_function tf;
    tf.colors = {{0.0, r, g, b}, {1.0, r, g, b}};
    tf.opacities = {{0.0, a}, {1.0, a}};
    return tf;
}

// A cube of n^3 voxels of value 1, one brick, seen orthographically along -x.
struct cube_view {
    dims3 d;
    brick b;
    camera cam;
    explicit cube_view(std::int64_t n) : d{n, n, n} {
        const auto field = testing::sample_field(d, [](double, double, double) { return 1.0f; });
        b = init_brick(testing::extract(field, d, box3::whole(d)), scalar_type::f32, box3::whole(d), box3::whole(d), d, {0, 1});
        camera_params p;
        p.azimuth_deg = 0;
        p.elevation_deg = 0;
        p.ortho = true;
        p.width = 48;
        p.height = 40;
        cam = make_camera(p, d, {1, 1, 1}, 0);
    }
    // Whether pixel (x, y)'s ray runs inside the cube's silhouette, and how far from its edge.
    double inside_margin(int x, int y) const {
        const ray r = cam.ray_through(x, y);
        const double n1 = static_cast<double>(d.x - 1);
        return std::min({r.origin[1], n1 - r.origin[1], r.origin[2], n1 - r.origin[2]});
    }
};

}  // namespace

BOOST_AUTO_TEST_SUITE(raycast)

BOOST_AUTO_TEST_CASE(uniform_cube_along_an_axis_has_opacity_one_minus_one_minus_a_to_the_n_and_nothing_outside) {
    const std::int64_t n = 17;
    const cube_view v(n);
    const double a = 0.05;
    image out;
    render_brick(v.b, v.cam, constant_tf(1.0, 0.5, 0.25, a), {1.0, false, 1.0}, out);
    BOOST_REQUIRE_EQUAL(out.width, 48);
    const double expect = 1 - std::pow(1 - a, static_cast<double>(n));  // samples at x = 16, 15, ..., 0
    int inside = 0, outside = 0;
    for (int y = 0; y < out.height; ++y)
        for (int x = 0; x < out.width; ++x) {
            const float* p = &out.rgba[4 * (static_cast<std::size_t>(y) * 48 + static_cast<std::size_t>(x))];
            const double m = v.inside_margin(x, y);
            if (std::abs(m) < 1e-6) continue;  // a ray grazing the face: either answer is right
            if (m > 0) {
                ++inside;
                BOOST_TEST(p[3] == expect, boost::test_tools::tolerance(1e-5));
                BOOST_TEST(p[0] == expect * 1.0, boost::test_tools::tolerance(1e-5));
                BOOST_TEST(p[1] == expect * 0.5, boost::test_tools::tolerance(1e-5));
                BOOST_TEST(p[2] == expect * 0.25, boost::test_tools::tolerance(1e-5));
            } else {
                ++outside;
                BOOST_TEST(p[3] == 0.0f);
                BOOST_TEST(p[0] == 0.0f);
            }
        }
    BOOST_TEST(inside > 100);
    BOOST_TEST(outside > 100);
}

BOOST_AUTO_TEST_CASE(opacity_correction_makes_half_steps_give_the_same_opacity_per_length) {
    const std::int64_t n = 17;
    const cube_view v(n);
    const double a = 0.05;
    image out;
    render_brick(v.b, v.cam, constant_tf(1, 1, 1, a), {0.5, false, 1.0}, out);
    // 2n - 1 samples at half a voxel apart, each with opacity 1 - (1 - a)^0.5.
    const double expect = 1 - std::pow(1 - a, (2.0 * n - 1) / 2);
    const int x = 24, y = 20;
    BOOST_REQUIRE_GT(v.inside_margin(x, y), 1.0);
    BOOST_TEST(out.rgba[4 * (static_cast<std::size_t>(y) * 48 + x) + 3] == expect, boost::test_tools::tolerance(1e-5));
}

BOOST_AUTO_TEST_CASE(early_ray_termination_stops_a_ray_at_the_threshold) {
    const cube_view v(33);
    const double a = 0.2;
    image out;
    render_brick(v.b, v.cam, constant_tf(1, 1, 1, a), {1.0, false, 0.9}, out);
    // The first k with 1 - 0.8^k >= 0.9 is k = 11.
    const double expect = 1 - std::pow(0.8, 11);
    BOOST_TEST(out.rgba[4 * (20 * 48 + 24) + 3] == expect, boost::test_tools::tolerance(1e-5));
}

BOOST_AUTO_TEST_CASE(shading_keeps_every_pixel_a_valid_premultiplied_colour) {
    const dims3 d{24, 20, 22};
    const auto field = testing::vortex_rings(d);
    const brick b = init_brick(testing::extract(field, d, box3::whole(d)), scalar_type::f32, box3::whole(d), box3::whole(d), d, {0, 1});
    camera_params p;
    p.width = p.height = 32;
    image out;
    const auto st = render_brick(b, make_camera(p, d, {1, 1, 1}, 0), load_transfer_function("vorticity", {0, 1}), {}, out);
    BOOST_TEST(st.samples > 0u);
    double sum = 0;
    for (std::size_t i = 0; i < out.pixels(); ++i) {
        const float* q = &out.rgba[4 * i];
        BOOST_TEST(q[3] <= 1.0f + 1e-6f);
        for (int c = 0; c < 3; ++c) BOOST_TEST(q[c] <= q[3] + 1e-6f);
        sum += q[3];
    }
    BOOST_TEST(sum > 1.0);  // the rings show
}

BOOST_AUTO_TEST_SUITE_END()
