// Pre-integrated classification: the table against the 1-D table and its own skipping rule, and
// frames against one-sample classification and a fine-step reference.
#include <boost/test/unit_test.hpp>

#include <algorithm>
#include <cmath>
#include <random>

#include "common/error.hpp"
#include "render/preintegration.hpp"
#include "render/raycast.hpp"
#include "render/testing_fields.hpp"
#include "volume/decompose.hpp"

using namespace tvvr;
using namespace tvvr::render;

namespace {

render_options options(double step, bool preint, bool jitter = false, bool shaded = true) {
    render_options o{step, shaded, 0.98};
    o.preintegrated = preint;
    o.jitter = jitter;
    return o;
}

// Opaque above 0.45, clear below: a surface far thinner than a step of one voxel.
transfer_function steep_tf() {
    transfer_function tf;
    tf.colors = {{0.0, 0.2, 0.3, 0.9}, {0.5, 0.9, 0.8, 0.3}, {1.0, 1.0, 0.2, 0.1}};
    tf.opacities = {{0.0, 0.0}, {0.45, 0.0}, {0.452, 0.8}, {1.0, 0.8}};
    return tf;
}

struct scene {
    dims3 d{48, 40, 36};
    brick b;
    camera cam;
    scene(double az, double el) {
        const auto field = testing::vortex_rings(d, 0.3);
        b = init_brick(testing::extract(field, d, box3::whole(d)), scalar_type::f32, box3::whole(d), box3::whole(d), d, {0, 1});
        camera_params p;
        p.azimuth_deg = az;
        p.elevation_deg = el;
        p.ortho = az == 0 && el == 0;
        p.distance = 1.3;
        p.width = 64;
        p.height = 56;
        cam = make_camera(p, d, {1, 1, 1}, 0);
    }
    image render(const transfer_function& tf, const render_options& o) const {
        image out;
        render_brick(b, cam, tf, o, out);
        return out;
    }
};

double rms(const image& a, const image& b) {
    double s = 0;
    for (std::size_t i = 0; i < a.rgba.size(); ++i) s += (a.rgba[i] - b.rgba[i]) * (a.rgba[i] - b.rgba[i]);
    return std::sqrt(s / static_cast<double>(a.rgba.size()));
}
double max_difference(const image& a, const image& b) {
    double m = 0;
    for (std::size_t i = 0; i < a.rgba.size(); ++i) m = std::max(m, static_cast<double>(std::abs(a.rgba[i] - b.rgba[i])));
    return m;
}
double coverage(const image& a) {
    double c = 0;
    for (std::size_t i = 3; i < a.rgba.size(); i += 4) c += a.rgba[i];
    return c;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(preintegration)

BOOST_AUTO_TEST_CASE(the_diagonal_is_the_one_sample_table_and_every_entry_a_premultiplied_colour) {
    const auto tf = load_transfer_function("vorticity", {0, 1});
    for (double step : {0.25, 1.0, 2.0}) {
        const preint_table t = make_preint_table(tf, step, 129);
        BOOST_TEST(t.entries.size() == 129u * 129u);
        double worst = 0;
        for (int i = 0; i < 129; ++i) {
            const auto c = tf.evaluate(i / 128.0);
            const double a = 1.0 - std::pow(1.0 - c[3], step);
            const auto& e = t.entries[static_cast<std::size_t>(i * 129 + i)];
            worst = std::max({worst, std::abs(e[3] - a), std::abs(e[0] - c[0] * a), std::abs(e[1] - c[1] * a), std::abs(e[2] - c[2] * a)});
        }
        BOOST_TEST_CONTEXT("step " << step) {
            BOOST_TEST(worst <= 1e-6);
            for (const auto& e : t.entries) {
                BOOST_TEST((e[3] >= 0 && e[3] <= 1));
                BOOST_TEST((e[0] <= e[3] + 1e-7f && e[1] <= e[3] + 1e-7f && e[2] <= e[3] + 1e-7f));
            }
        }
    }
}

BOOST_AUTO_TEST_CASE(a_segment_across_a_thin_opaque_band_is_opaque_where_its_ends_are_clear) {
    // Opacity 1 per voxel only in [0.49, 0.51]: a segment from 0.2 to 0.8 crosses the band, so
    // it absorbs (one-sample classification sees two clear ends); its opacity is
    // 1 - exp(-step * mean extinction), the band a thirtieth of the way.
    transfer_function tf;
    tf.colors = {{0.0, 1, 1, 1}, {1.0, 1, 1, 1}};
    tf.opacities = {{0.0, 0.0}, {0.49, 0.0}, {0.4901, 0.9}, {0.5099, 0.9}, {0.51, 0.0}, {1.0, 0.0}};
    const preint_table t = make_preint_table(tf, 1.0, 101);  // grid 0, 0.01, ..., 1
    const auto& across = t.entries[20 * 101 + 80];
    const double expect = 1.0 - std::exp(-std::log(10.0) * 0.02 / 0.6);
    BOOST_TEST(std::abs(across[3] - expect) < 0.08 * expect);  // 16 trapezoids a grid step
    BOOST_TEST(t.entries[20 * 101 + 20][3] == 0.0f);
    BOOST_TEST(t.entries[80 * 101 + 80][3] == 0.0f);
    BOOST_TEST(t.entries[80 * 101 + 20][3] == across[3]);  // the other direction absorbs the same
}

BOOST_AUTO_TEST_CASE(any_visible_is_false_only_where_every_entry_a_lookup_reads_is_zero) {
    const auto tf = steep_tf();
    const preint_table t = make_preint_table(tf, 1.0, 64);
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    int invisible = 0;
    for (int trial = 0; trial < 2000; ++trial) {
        float lo = u(rng), hi = u(rng);
        if (lo > hi) std::swap(lo, hi);
        hi = std::min(1.0f, lo + (hi - lo) * 0.2f);
        if (t.any_visible(lo, hi)) continue;
        ++invisible;
        const int a = static_cast<int>(lo * 63), b = std::min(63, static_cast<int>(hi * 63) + 1);
        for (int i = a; i <= b; ++i)
            for (int j = a; j <= b; ++j) BOOST_TEST(t.entries[static_cast<std::size_t>(i * 64 + j)][3] == 0.0f);
    }
    BOOST_TEST(invisible > 100);
    BOOST_TEST(t.any_visible(0.44f, 0.46f));
    BOOST_TEST(!t.any_visible(0.1f, 0.3f));
}

BOOST_AUTO_TEST_CASE(a_constant_map_gives_the_one_sample_frame) {
    // Every segment of a constant map is the diagonal: pre-integration changes nothing.
    transfer_function tf;
    tf.colors = {{0.0, 0.9, 0.5, 0.2}, {1.0, 0.9, 0.5, 0.2}};
    tf.opacities = {{0.0, 0.07}, {1.0, 0.07}};
    const scene s(35, 25);
    for (double step : {1.0, 0.5}) {
        const image plain = s.render(tf, options(step, false, true)), pre = s.render(tf, options(step, true, true));
        BOOST_TEST_CONTEXT("step " << step) {
            BOOST_TEST(coverage(plain) > 10.0);
            BOOST_TEST(max_difference(plain, pre) <= 1e-5);
        }
    }
}

BOOST_AUTO_TEST_CASE(on_a_steep_map_a_one_voxel_step_is_nearer_the_fine_reference_and_both_modes_converge) {
    // Unshaded, along an axis (where one-sample steps show slabs): the surface opacity of a
    // segment that crosses it is what the fine steps find, not all or nothing. Shaded frames and
    // oblique views are measured in docs/rendering.md (a peak between two samples escapes both
    // modes; shading takes the back sample's gradient).
    const auto tf = steep_tf();
    for (const auto& [az, el] : {std::pair{0.0, 0.0}, std::pair{35.0, 25.0}}) {
        const scene s(az, el);
        const image ref = s.render(tf, options(0.125, false, false, false));
        BOOST_TEST(coverage(ref) > 50.0);
        const double plain1 = rms(s.render(tf, options(1.0, false, false, false)), ref);
        const double pre1 = rms(s.render(tf, options(1.0, true, false, false)), ref);
        const double pre_fine = rms(s.render(tf, options(0.125, true, false, false)), ref);
        BOOST_TEST_CONTEXT("azimuth " << az << ": step 1 plain " << plain1 << ", preintegrated " << pre1 << "; step 0.125 "
                                      << pre_fine) {
            if (az == 0) BOOST_TEST(pre1 < 0.5 * plain1);     // 0.0049 against 0.027 when written
            if (az != 0) BOOST_TEST(pre_fine < 0.25 * pre1);  // 0.004 against 0.031
            BOOST_TEST(pre_fine < 0.006);  // the reference's own step error is of this order
        }
    }
}

BOOST_AUTO_TEST_CASE(a_table_the_caller_built_renders_what_render_brick_builds_itself) {
    const scene sc(30, 20);
    const auto tf = steep_tf();
    render_options own = options(1.0, true, true);
    const preint_table table = make_preint_table(tf, own.step_voxels / 2, own.preint_table_size);
    render_options given = own;
    given.preint = &table;
    const image a = sc.render(tf, own), b = sc.render(tf, given);
    BOOST_TEST(a.rgba == b.rgba);
    // The table is what the call uses: another map's table gives another picture.
    transfer_function other = steep_tf();
    other.opacity_scale = 0.25;
    const preint_table thin = make_preint_table(other, own.step_voxels / 2, own.preint_table_size);
    given.preint = &thin;
    BOOST_TEST(sc.render(tf, given).rgba == sc.render(other, own).rgba);
    BOOST_TEST(rms(a, sc.render(tf, given)) > 0);
}

BOOST_AUTO_TEST_CASE(a_brick_of_a_decomposition_refuses_steps_longer_than_the_ghost_layer) {
    const dims3 d{24, 20, 18};
    const auto field = testing::vortex_rings(d);
    const decomposition dec = decompose(d, 2);
    const brick b = init_brick(testing::extract(field, d, dec.data_box(0)), scalar_type::f32, dec.data_box(0), dec.cores[0], d, {0, 1});
    camera_params p;
    p.width = p.height = 16;
    const camera cam = make_camera(p, d, {1, 1, 1}, 0);
    image out;
    BOOST_CHECK_THROW(render_brick(b, cam, steep_tf(), options(2.5, true), out), tvvr::error);
    BOOST_CHECK_NO_THROW(render_brick(b, cam, steep_tf(), options(2.0, true), out));
    BOOST_CHECK_NO_THROW(render_brick(b, cam, steep_tf(), options(2.5, false), out));
}

BOOST_AUTO_TEST_SUITE_END()
