// The property that makes the renderer trustworthy: any number of bricks gives the single-brick frame.
#include <boost/test/unit_test.hpp>

#include <string>

#include "frames.hpp"

using namespace tvvr;
using namespace tvvr::composite;
using namespace tvvr::composite::testing;

namespace {

struct view {
    std::string name;
    tvvr::camera_params p;
};

std::vector<view> views() {
    std::vector<view> v;
    auto add = [&](std::string name, double az, double el, double dist, bool ortho) {
        tvvr::camera_params p;
        p.azimuth_deg = az;
        p.elevation_deg = el;
        p.distance = dist;
        p.ortho = ortho;
        p.width = 56;
        p.height = 48;
        v.push_back({std::move(name), p});
    };
    add("orthographic along -x", 0, 0, 2, true);
    add("orthographic along +y", -90, 0, 2, true);
    add("orthographic from straight above", 0, 90, 2, true);
    add("oblique perspective", 35, 25, 2, false);
    add("perspective close to the volume", 215, -30, 0.55, false);
    add("perspective with the eye inside the volume", 60, 20, 0.15, false);
    return v;
}

std::vector<strategy> strategies_for(int n) {
    if ((n & (n - 1)) == 0) return {strategy::binary_swap, strategy::direct_send};
    return {strategy::direct_send};
}

const char* name(strategy s) { return s == strategy::binary_swap ? "binary swap" : "direct send"; }

}  // namespace

BOOST_AUTO_TEST_SUITE(partition_invariance)

BOOST_AUTO_TEST_CASE(frames_of_1_to_8_bricks_equal_the_single_brick_frame_within_1e_5_without_early_termination) {
    const scene s;
    const render::render_options opt{1.0, true, 1.0};
    for (const auto& v : views()) {
        const auto cam = render::make_camera(v.p, s.dims, {1, 1, 1}, 0);
        const auto reference = render_frame(s, cam, 1, strategy::direct_send, opt);
        double coverage = 0;
        for (std::size_t i = 3; i < reference.rgba.size(); i += 4) coverage += reference.rgba[i];
        BOOST_TEST_CONTEXT(v.name) { BOOST_TEST(coverage > 1.0); }  // the oracle shows something
        for (int n = 2; n <= 8; ++n)
            for (strategy k : strategies_for(n)) {
                BOOST_TEST_CONTEXT(v.name << ", " << n << " bricks, " << name(k)) {
                    const auto frame = render_frame(s, cam, n, k, opt);
                    BOOST_TEST(max_difference(frame, reference) <= 1e-5);
                }
            }
    }
}

BOOST_AUTO_TEST_CASE(with_early_termination_at_t_frames_stay_within_one_minus_t_of_the_single_brick_frame) {
    const scene s;
    for (double t : {0.9, 0.98}) {
        const render::render_options opt{1.0, true, t};
        for (const auto& v : views()) {
            const auto cam = render::make_camera(v.p, s.dims, {1, 1, 1}, 0);
            const auto reference = render_frame(s, cam, 1, strategy::direct_send, opt);
            for (int n : {2, 3, 5, 7, 8})
                for (strategy k : strategies_for(n)) {
                    BOOST_TEST_CONTEXT(v.name << ", T " << t << ", " << n << " bricks, " << name(k)) {
                        BOOST_TEST(max_difference(render_frame(s, cam, n, k, opt), reference) <= (1 - t) + 1e-5);
                    }
                }
        }
    }
}

BOOST_AUTO_TEST_CASE(anisotropic_spacing_and_half_voxel_steps_keep_the_invariance) {
    const scene s;
    const render::render_options opt{0.5, true, 1.0};
    tvvr::camera_params p;
    p.width = 40;
    p.height = 40;
    const auto cam = render::make_camera(p, s.dims, {1.0, 1.5, 0.75}, 3);
    const auto reference = render_frame(s, cam, 1, strategy::direct_send, opt);
    for (int n : {3, 4, 6})
        BOOST_TEST_CONTEXT(n << " bricks") { BOOST_TEST(max_difference(render_frame(s, cam, n, strategy::automatic, opt), reference) <= 1e-5); }
}

BOOST_AUTO_TEST_SUITE_END()

BOOST_AUTO_TEST_SUITE(jittered_sampling)

// The jitter is a hash of the global pixel, so every decomposition shifts a ray by the same amount.
BOOST_AUTO_TEST_CASE(jittered_frames_of_1_to_4_bricks_are_identical_and_differ_from_unjittered_ones) {
    const scene s;
    render::render_options opt{1.0, true, 1.0};
    opt.jitter = true;
    render::render_options plain = opt;
    plain.jitter = false;
    for (const auto& v : views()) {
        const auto cam = render::make_camera(v.p, s.dims, {1, 1, 1}, 0);
        const auto reference = render_frame(s, cam, 1, strategy::direct_send, opt);
        BOOST_TEST_CONTEXT(v.name) { BOOST_TEST(max_difference(reference, render_frame(s, cam, 1, strategy::direct_send, plain)) > 1e-3); }
        for (int n = 2; n <= 4; ++n)
            BOOST_TEST_CONTEXT(v.name << ", " << n << " bricks") {
                BOOST_TEST(max_difference(render_frame(s, cam, n, strategy::direct_send, opt), reference) <= 1e-5);
            }
    }
}

BOOST_AUTO_TEST_SUITE_END()

BOOST_AUTO_TEST_SUITE(preintegrated_sampling)

// A segment that crosses a brick face belongs to the brick that owns its back sample, which reads
// the front sample's value from its ghost layer: the same voxels, the same arithmetic.
BOOST_AUTO_TEST_CASE(preintegrated_frames_of_1_to_8_bricks_equal_the_single_brick_frame_within_1e_5) {
    const scene s;
    for (bool jitter : {false, true}) {
        render::render_options opt{1.0, true, 1.0};
        opt.preintegrated = true;
        opt.jitter = jitter;
        render::render_options plain = opt;
        plain.preintegrated = false;
        for (const auto& v : views()) {
            const auto cam = render::make_camera(v.p, s.dims, {1, 1, 1}, 0);
            const auto reference = render_frame(s, cam, 1, strategy::direct_send, opt);
            BOOST_TEST_CONTEXT(v.name << (jitter ? ", jittered" : "")) {
                BOOST_TEST(max_difference(reference, render_frame(s, cam, 1, strategy::direct_send, plain)) > 1e-3);
            }
            for (int n = 2; n <= 8; ++n)
                BOOST_TEST_CONTEXT(v.name << (jitter ? ", jittered, " : ", ") << n << " bricks") {
                    BOOST_TEST(max_difference(render_frame(s, cam, n, strategy::direct_send, opt), reference) <= 1e-5);
                }
        }
    }
}

BOOST_AUTO_TEST_CASE(preintegrated_frames_keep_the_invariance_with_anisotropic_spacing_and_short_steps) {
    const scene s;
    render::render_options opt{0.5, true, 1.0};
    opt.preintegrated = true;
    tvvr::camera_params p;
    p.width = 40;
    p.height = 40;
    const auto cam = render::make_camera(p, s.dims, {1.0, 1.5, 0.75}, 3);
    const auto reference = render_frame(s, cam, 1, strategy::direct_send, opt);
    for (int n : {3, 4, 6})
        BOOST_TEST_CONTEXT(n << " bricks") { BOOST_TEST(max_difference(render_frame(s, cam, n, strategy::automatic, opt), reference) <= 1e-5); }
}

BOOST_AUTO_TEST_SUITE_END()
