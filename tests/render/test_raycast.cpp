// The ray caster against analytic answers: a uniform cube seen along an axis.
#include <boost/test/unit_test.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include "render/raycast.hpp"
#include "render/testing_fields.hpp"
#include "volume/decompose.hpp"

using namespace tvvr;
using namespace tvvr::render;

namespace {

// Samples at t0 + k * step exactly (no per-pixel jitter): the analytic answers below count them.
render_options unjittered(double step, bool shaded, double ert) {
    render_options o{step, shaded, ert};
    o.jitter = false;
    return o;
}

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
    render_brick(v.b, v.cam, constant_tf(1.0, 0.5, 0.25, a), unjittered(1.0, false, 1.0), out);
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
    render_brick(v.b, v.cam, constant_tf(1, 1, 1, a), unjittered(0.5, false, 1.0), out);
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
    render_brick(v.b, v.cam, constant_tf(1, 1, 1, a), unjittered(1.0, false, 0.9), out);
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
    const auto st = render_brick(b, make_camera(p, d, {1, 1, 1}, 0), load_transfer_function("vorticity", {0, 1}), unjittered(1.0, true, 0.98), out);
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

BOOST_AUTO_TEST_CASE(nan_and_infinite_voxels_are_transparent_and_counted_once_per_voxel) {
    // A 17^3 cube of 1.0 under an opaque map (opaque at 0 and at 1 too): the rows y < 8 are NaN,
    // +inf and -inf in turn. An infinity must not clamp to an opaque 1 or 0, and a NaN must not
    // index the table: rays that meet only those rows stay exactly clear.
    const std::int64_t n = 17;
    const dims3 d{n, n, n};
    const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
    std::uint64_t bad = 0;
    const auto field = testing::sample_field(d, [&](double x, double y, double) {
        if (y >= 8) return 1.0f;
        ++bad;
        const int k = static_cast<int>(x) % 3;
        return k == 0 ? nan : k == 1 ? inf : -inf;
    });
    const brick b = init_brick(testing::extract(field, d, box3::whole(d)), scalar_type::f32, box3::whole(d), box3::whole(d), d, {0, 1});
    BOOST_TEST(b.nonfinite == bad);
    BOOST_TEST(bad == static_cast<std::uint64_t>(8 * n * n));
    const cube_view v(n);
    image out;
    render_brick(b, v.cam, constant_tf(1, 1, 1, 0.5), unjittered(1.0, true, 1.0), out);
    int clear = 0, opaque = 0;
    for (int y = 0; y < out.height; ++y)
        for (int x = 0; x < out.width; ++x) {
            const float* p = &out.rgba[4 * (static_cast<std::size_t>(y) * static_cast<std::size_t>(out.width) + static_cast<std::size_t>(x))];
            for (int c = 0; c < 4; ++c) BOOST_TEST_REQUIRE(std::isfinite(p[c]));
            const ray r = v.cam.ray_through(x, y);
            if (v.inside_margin(x, y) < 0.5) continue;
            if (r.origin[1] < 6.5) {  // every sample interpolates a NaN row
                BOOST_TEST(p[3] == 0.0f);
                ++clear;
            } else if (r.origin[1] > 8.5) {
                BOOST_TEST(p[3] > 0.99f);
                ++opaque;
            }
        }
    BOOST_TEST(clear > 0);
    BOOST_TEST(opaque > 0);
    // Split into bricks, each voxel is counted by the one brick whose core holds it.
    const decomposition dec = decompose(d, 5);
    std::uint64_t sum = 0;
    for (int i = 0; i < dec.size(); ++i) {
        const box3 db = dec.data_box(i);
        sum += init_brick(testing::extract(field, d, db), scalar_type::f32, db, dec.cores[static_cast<std::size_t>(i)], d, {0, 1}).nonfinite;
    }
    BOOST_TEST(sum == bad);
}

BOOST_AUTO_TEST_CASE(a_nan_colour_paints_nan_samples_and_bricks_agree_with_the_whole_volume) {
    // A 17^3 field clear everywhere (value 0 under a map clear at 0) with a NaN slab y < 6: with
    // NanColor yellow at opacity 0.5 the slab shows yellow, and a 5-brick render composited in
    // visibility order equals the one-brick render (skipping must not hide NaN in any brick).
    const std::int64_t n = 17;
    const dims3 d{n, n, n};
    const auto field = testing::sample_field(d, [](double, double y, double) {
        return y < 6 ? std::numeric_limits<float>::quiet_NaN() : 0.0f;
    });
    transfer_function tf = constant_tf(1, 1, 1, 0.0);
    tf.nan_color = std::array<double, 4>{1, 1, 0, 0.5};
    const cube_view v(n);
    const brick whole = init_brick(testing::extract(field, d, box3::whole(d)), scalar_type::f32, box3::whole(d), box3::whole(d), d, {0, 1});
    image one;
    render_brick(whole, v.cam, tf, {1.0, false, 1.0}, one);
    const decomposition dec = decompose(d, 5);
    image sum(v.cam.width, v.cam.height);
    // Along -x every brick's partial image is disjoint or ordered by x; compose front (high x) to back.
    std::vector<int> order(static_cast<std::size_t>(dec.size()));
    for (int i = 0; i < dec.size(); ++i) order[static_cast<std::size_t>(i)] = i;
    std::sort(order.begin(), order.end(), [&](int a, int b) { return dec.cores[static_cast<std::size_t>(a)].lo[0] > dec.cores[static_cast<std::size_t>(b)].lo[0]; });
    for (int i : order) {
        const box3 db = dec.data_box(i);
        const brick bi = init_brick(testing::extract(field, d, db), scalar_type::f32, db, dec.cores[static_cast<std::size_t>(i)], d, {0, 1});
        image part;
        render_brick(bi, v.cam, tf, {1.0, false, 1.0}, part);
        for (std::size_t p = 0; p < sum.pixels(); ++p) {
            const float t = 1.0f - sum.rgba[4 * p + 3];
            for (int c = 0; c < 4; ++c) sum.rgba[4 * p + static_cast<std::size_t>(c)] += t * part.rgba[4 * p + static_cast<std::size_t>(c)];
        }
    }
    int yellow = 0;
    for (int y = 0; y < one.height; ++y)
        for (int x = 0; x < one.width; ++x) {
            const std::size_t p = static_cast<std::size_t>(y) * static_cast<std::size_t>(one.width) + static_cast<std::size_t>(x);
            for (int c = 0; c < 4; ++c) BOOST_TEST(sum.rgba[4 * p + static_cast<std::size_t>(c)] == one.rgba[4 * p + static_cast<std::size_t>(c)], boost::test_tools::tolerance(1e-5f));
            if (v.inside_margin(x, y) > 0.5 && v.cam.ray_through(x, y).origin[1] < 4.5) {
                BOOST_TEST(one.rgba[4 * p + 3] > 0.99f);  // 17 samples at opacity 0.5
                BOOST_TEST(one.rgba[4 * p + 2] == 0.0f);  // yellow: no blue
                ++yellow;
            } else if (v.inside_margin(x, y) > 0.5 && v.cam.ray_through(x, y).origin[1] > 7.5) {
                BOOST_TEST(one.rgba[4 * p + 3] == 0.0f);
            }
        }
    BOOST_TEST(yellow > 0);
}

BOOST_AUTO_TEST_SUITE_END()
