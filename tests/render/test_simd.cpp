// The SIMD kernel against the scalar reference loop, at every instruction set this CPU offers.
#include <boost/test/unit_test.hpp>

#include <hwy/targets.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <cfenv>
#include <string>
#include <vector>

#include "render/raycast.hpp"
#include "render/testing_fields.hpp"
#include "volume/decompose.hpp"

using namespace tvvr;
using namespace tvvr::render;

namespace {

using kernel_kind = render_options::kernel_kind;

// The dispatch targets to test: every target compiled in that this CPU runs. The ones compiled in
// that it lacks are named once, so a skipped target is visible in the test log.
std::vector<std::int64_t> targets() {
    static const bool said = [] {
        std::string skipped, tested;
        for (std::int64_t t : hwy::SupportedAndGeneratedTargets()) tested += std::string(" ") + hwy::TargetName(t);
        for (std::int64_t t = HWY_TARGETS; t != 0; t &= t - 1) {
            const std::int64_t one = t & ~(t - 1);
            if ((hwy::SupportedTargets() & one) == 0) skipped += std::string(" ") + hwy::TargetName(one);
        }
        std::printf("SIMD tests at%s; skipped, as this CPU lacks them:%s\n", tested.c_str(), skipped.empty() ? " none" : skipped.c_str());
        return true;
    }();
    (void)said;
    return hwy::SupportedAndGeneratedTargets();
}

// Forces the dispatch to one target for the scope; back to the CPU's choice afterwards.
struct forced_target {
    explicit forced_target(std::int64_t t) { hwy::SetSupportedTargetsForTest(t); }
    ~forced_target() { hwy::SetSupportedTargetsForTest(0); }
    forced_target(const forced_target&) = delete;
    forced_target& operator=(const forced_target&) = delete;
};

struct volume {
    dims3 d;
    std::vector<float> field;
    brick b;
    volume(dims3 dims, double phase = 0.0) : d(dims), field(testing::vortex_rings(dims, phase)) {
        b = init_brick(testing::extract(field, d, box3::whole(d)), scalar_type::f32, box3::whole(d), box3::whole(d), d, {0, 1});
    }
};

camera view(dims3 d, int w, int h, double az, double el, double dist, bool ortho) {
    camera_params p;
    p.width = w;
    p.height = h;
    p.azimuth_deg = az;
    p.elevation_deg = el;
    p.distance = dist;
    p.ortho = ortho;
    return make_camera(p, d, {1, 1, 1}, 0);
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

render_options with(render_options o, kernel_kind k, bool skip = true) {
    o.kernel = k;
    o.skip_empty = skip;
    return o;
}

// Renders with both kernels at every target; checks SIMD == scalar within 1e-5 per channel, and
// that the frame shows something (else the comparison proves nothing).
void check_kernels_agree(const brick& b, const camera& cam, const transfer_function& tf, const render_options& opt,
                         const std::string& what) {
    for (std::int64_t t : targets()) {
        const forced_target force(t);
        image scalar, simd;
        const auto ss = render_brick(b, cam, tf, with(opt, kernel_kind::scalar), scalar);
        // Both marches of the SIMD kernel: over the runs of the walk and with its own cell checks.
        for (const auto march : {render_options::simd_march::walked, render_options::simd_march::direct}) {
            render_options checked = with(opt, kernel_kind::simd);
            checked.check_setup = true;  // and every ray's set-up in double lanes against setup_ray's
            checked.march = march;
            const auto vs = render_brick(b, cam, tf, checked, simd);
            BOOST_TEST_CONTEXT(what << " at " << hwy::TargetName(t) << (march == render_options::simd_march::walked ? ", walked" : ", direct")) {
                BOOST_TEST(vs.setup_mismatches == 0u);
                BOOST_TEST(coverage(scalar) > 0.5);
                BOOST_TEST(max_difference(simd, scalar) <= 1e-5);
                BOOST_TEST(vs.rays == ss.rays);
                BOOST_TEST(vs.samples == ss.samples);
                BOOST_TEST(vs.skipped == ss.skipped);
            }
        }
    }
}

}  // namespace

BOOST_AUTO_TEST_SUITE(simd_kernel)

BOOST_AUTO_TEST_CASE(simd_equals_scalar_on_an_odd_sized_volume_and_image_at_every_target) {
    const volume v({37, 29, 23});
    const auto tf = load_transfer_function("vorticity", {0, 1});
    for (double ert : {1.0, 0.98, 0.6})
        for (bool shaded : {true, false}) {
            const camera cam = view(v.d, 61, 47, 35, 25, 1.2, false);
            check_kernels_agree(v.b, cam, tf, {1.0, shaded, ert}, "ert " + std::to_string(ert) + (shaded ? " shaded" : " unshaded"));
        }
    check_kernels_agree(v.b, view(v.d, 33, 31, 215, -30, 0.55, false), tf, {0.37, true, 0.98}, "close perspective, step 0.37");
    check_kernels_agree(v.b, view(v.d, 33, 31, 60, 20, 0.15, false), tf, {1.0, true, 0.98}, "eye inside the volume");
}

// More rays than the walk takes at a time (walk_chunk_rays, 4096): lanes drain at the end of each
// chunk and start the next, and every chunk's runs are its own.
BOOST_AUTO_TEST_CASE(simd_equals_scalar_over_several_chunks_of_walked_rays) {
    const volume v({37, 29, 23});
    const auto tf = load_transfer_function("vorticity", {0, 1});
    const camera cam = view(v.d, 160, 120, 35, 25, 1.2, false);
    image scalar;
    const auto ss = render_brick(v.b, cam, tf, with({1.0, true, 0.98}, kernel_kind::scalar), scalar);
    BOOST_TEST_REQUIRE(ss.rays > 3u * 4096u);  // at least four chunks
    check_kernels_agree(v.b, cam, tf, {1.0, true, 0.98}, "160x120, several chunks");
}

// A map that shows every value: no macro cell is invisible, so the walked march takes each ray's
// owned samples as one run without walking (raycast_walk-inl.hpp), and still equals the scalar loop.
BOOST_AUTO_TEST_CASE(simd_equals_scalar_where_every_macro_cell_is_visible) {
    const volume v({37, 29, 23});
    auto tf = load_transfer_function("grayscale", {0, 1});
    for (auto& p : tf.opacities) p.alpha = std::max(p.alpha, 0.05);
    for (double ert : {1.0, 0.98})
        for (std::int64_t t : targets()) {
            const forced_target force(t);
            image scalar;
            const auto ss = render_brick(v.b, view(v.d, 61, 47, 35, 25, 1.2, false), tf, with({1.0, true, ert}, kernel_kind::scalar), scalar);
            BOOST_TEST(ss.skipped == 0u);  // nothing to skip: the case this test is for
        }
    for (double ert : {1.0, 0.98, 0.6})
        check_kernels_agree(v.b, view(v.d, 61, 47, 35, 25, 1.2, false), tf, {1.0, true, ert}, "every cell visible, ert " + std::to_string(ert));
}

// Slabs along z, 6 voxels shown and 26 hidden in turn: two macro cells in every four see only hidden
// voxels (a cell's range spans its 8 voxels and one more each side), so a ray along z crosses 8
// visible runs, more than the walk's 4 slots of completed runs a lane holds: the walk moves full
// slots to the lane's list mid-ray (raycast_walk-inl.hpp) and must keep the runs' order. Its long
// rays also caught the scalar loop placing samples with libm's fused fmaf on targets without FMA,
// one rounding away from the SIMD kernel's positions (1.4e-5 apart; raycast_scalar-inl.hpp, madd).
BOOST_AUTO_TEST_CASE(simd_equals_scalar_for_rays_through_many_runs) {
    const dims3 d{40, 36, 256};
    const auto field = testing::sample_field(d, [](double x, double y, double z) {
        const bool shown = static_cast<int>(z) % 32 < 6;
        return static_cast<float>((shown ? 0.8 : 0.1) + 0.1 * std::sin(0.4 * x + 0.3 * y + 0.2 * z));
    });
    const brick b = init_brick(testing::extract(field, d, box3::whole(d)), scalar_type::f32, box3::whole(d), box3::whole(d), d, {0, 1});
    auto tf = load_transfer_function("grayscale", {0, 1});
    tf.opacities = {{0.0, 0.0}, {0.5, 0.0}, {0.7, 0.02}, {1.0, 0.05}};
    const camera along_z = view(d, 41, 37, 0, 90, 0.62, false), oblique = view(d, 41, 37, 10, 70, 0.7, false);
    for (std::int64_t t : targets()) {
        const forced_target force(t);
        image scalar;
        const auto ss = render_brick(b, along_z, tf, with({1.0, true, 1.0}, kernel_kind::scalar), scalar);
        BOOST_TEST(ss.rays > 500u);
        BOOST_TEST(ss.skipped > ss.samples / 2);  // the hidden slabs are skipped
    }
    check_kernels_agree(b, along_z, tf, {1.0, true, 1.0}, "many runs, along z");
    check_kernels_agree(b, oblique, tf, {1.0, true, 0.98}, "many runs, oblique");
}

BOOST_AUTO_TEST_CASE(simd_equals_scalar_with_gradients_from_the_values) {
    const volume v({37, 29, 23});
    const auto tf = load_transfer_function("vorticity", {0, 1});
    render_options o{1.0, true, 0.98};
    o.gradients = render_options::gradient_source::from_values;
    check_kernels_agree(v.b, view(v.d, 61, 47, 35, 25, 1.2, false), tf, o, "gradients from values");
    const volume thin({19, 17, 1});
    check_kernels_agree(thin.b, view(thin.d, 29, 27, 20, 60, 2, false), load_transfer_function("grayscale", {0, 1}), o,
                        "gradients from values, 1 voxel thick");
}

BOOST_AUTO_TEST_CASE(simd_equals_scalar_for_rays_parallel_to_each_axis) {
    const volume v({24, 20, 18});
    const auto tf = load_transfer_function("grayscale", {0, 1});
    check_kernels_agree(v.b, view(v.d, 35, 29, 0, 0, 2, true), tf, {1.0, true, 1.0}, "ortho along -x");
    check_kernels_agree(v.b, view(v.d, 35, 29, -90, 0, 2, true), tf, {1.0, true, 1.0}, "ortho along +y");
    check_kernels_agree(v.b, view(v.d, 35, 29, 0, 90, 2, true), tf, {1.0, true, 1.0}, "ortho from above");
}

BOOST_AUTO_TEST_CASE(simd_equals_scalar_on_a_volume_one_voxel_thick) {
    const volume v({19, 17, 1});
    const auto tf = load_transfer_function("grayscale", {0, 1});
    check_kernels_agree(v.b, view(v.d, 29, 27, 0, 90, 2, true), tf, {1.0, true, 1.0}, "1 voxel thick, seen from above");
    check_kernels_agree(v.b, view(v.d, 29, 27, 20, 60, 2, false), tf, {0.5, true, 1.0}, "1 voxel thick, oblique");
}

BOOST_AUTO_TEST_CASE(rows_of_rays_set_up_in_double_lanes_equal_the_scalar_set_up_bit_for_bit) {
    // setup_rays (a row's pixels in double lanes) against setup_ray (one pixel, the scalar loop's):
    // the samples each brick owns, the start, origin and direction, for perspective and orthographic
    // views (axis-parallel ones too, whose directions have zero components), an eye inside the
    // volume, jitter on and off, fractional steps, and the bricks of a decomposition.
    const dims3 d{37, 29, 23};
    const auto field = testing::vortex_rings(d, 0.25);
    const auto tf = load_transfer_function("vorticity", {0, 1});
    const camera cams[] = {view(d, 61, 47, 35, 25, 1.2, false),  view(d, 33, 31, 215, -30, 0.55, false),
                           view(d, 33, 31, 60, 20, 0.15, false), view(d, 35, 29, 0, 0, 2, true),
                           view(d, 35, 29, -90, 0, 2, true),     view(d, 35, 29, 0, 90, 2, true),
                           view(d, 40, 37, 123, -41, 1.7, true)};
    const decomposition dec = decompose(d, 4);
    std::uint64_t rays = 0;
    for (int i = -1; i < dec.size(); ++i) {
        const box3 db = i < 0 ? box3::whole(d) : dec.data_box(i), core = i < 0 ? box3::whole(d) : dec.cores[static_cast<std::size_t>(i)];
        const brick b = init_brick(testing::extract(field, d, db), scalar_type::f32, db, core, d, {0, 1});
        for (std::int64_t t : targets()) {
            const forced_target force(t);
            for (const camera& cam : cams)
                for (bool jitter : {true, false})
                    for (double step : {1.0, 0.37}) {
                        render_options o{step, true, 0.98};
                        o.jitter = jitter;
                        o.check_setup = true;
                        image out;
                        const auto st = render_brick(b, cam, tf, o, out);
                        rays += st.rays;
                        BOOST_TEST_CONTEXT("brick " << i << " at " << hwy::TargetName(t) << (cam.ortho ? " ortho" : " perspective")
                                                    << (jitter ? " jitter" : "") << " step " << step) {
                            BOOST_TEST(st.setup_mismatches == 0u);
                        }
                    }
        }
    }
    BOOST_TEST(rays > 10000u);
}

// The prefetch of the corner rows a few samples ahead (on by default only in bricks larger than the
// last-level cache) reads nothing into the frame: forced on, the SIMD frame and its counts are
// those of the kernel without it, bit for bit, at every target and in both marches, on a whole
// volume and on the bricks of a decomposition (whose data boxes start inside the volume, so a lane
// ahead of its brick's box clamps into it); and a brick large enough to prefetch by default gives
// the frame of one forced off.
BOOST_AUTO_TEST_CASE(prefetching_corner_rows_changes_no_bit_of_the_simd_frame) {
    using prefetch_kind = render_options::simd_prefetch;
    auto same = [](const brick& b, const camera& cam, const transfer_function& tf, render_options o, prefetch_kind with_it,
                   const std::string& what) {
        o.kernel = kernel_kind::simd;
        for (const auto march : {render_options::simd_march::walked, render_options::simd_march::direct}) {
            o.march = march;
            image on, off;
            o.prefetch = with_it;
            const auto a = render_brick(b, cam, tf, o, on);
            o.prefetch = prefetch_kind::off;
            const auto c = render_brick(b, cam, tf, o, off);
            BOOST_TEST_CONTEXT(what << " at " << hwy::TargetName(hwy::SupportedAndGeneratedTargets().front())
                                    << (march == render_options::simd_march::walked ? ", walked" : ", direct")) {
                BOOST_TEST(coverage(off) > 0.5);
                BOOST_TEST(std::memcmp(on.rgba.data(), off.rgba.data(), on.rgba.size() * sizeof(float)) == 0);
                BOOST_TEST(a.rays == c.rays);
                BOOST_TEST(a.samples == c.samples);
                BOOST_TEST(a.skipped == c.skipped);
            }
        }
    };
    const auto tf = load_transfer_function("vorticity", {0, 1});
    const dims3 d{37, 29, 23};
    const auto field = testing::vortex_rings(d, 0.25);
    const decomposition dec = decompose(d, 3);
    for (std::int64_t t : targets()) {
        const forced_target force(t);
        for (int i = -1; i < dec.size(); ++i) {
            const box3 db = i < 0 ? box3::whole(d) : dec.data_box(i), core = i < 0 ? box3::whole(d) : dec.cores[static_cast<std::size_t>(i)];
            const brick b = init_brick(testing::extract(field, d, db), scalar_type::f32, db, core, d, {0, 1});
            for (double ert : {1.0, 0.98})
                same(b, view(d, 61, 47, 35, 25, 1.2, false), tf, {1.0, true, ert}, prefetch_kind::on,
                     "brick " + std::to_string(i) + ", ert " + std::to_string(ert));
            if (i < 0)  // (a brick of it shows too little from there)
                same(b, view(d, 33, 31, 60, 20, 0.15, false), tf, {0.37, true, 0.98}, prefetch_kind::on, "eye inside, step 0.37");
        }
    }
    // 163^3 words are 34.6 MB, over the 32 MiB from which the kernel prefetches by default.
    const volume big({163, 163, 163});
    BOOST_TEST_REQUIRE(big.b.voxels.size() * sizeof(half4) >= std::size_t{32} << 20);
    for (std::int64_t t : targets()) {
        const forced_target force(t);
        same(big.b, view(big.d, 64, 48, 35, 25, 1.2, false), tf, {1.0, true, 0.98}, prefetch_kind::automatic, "163^3, default");
    }
}

BOOST_AUTO_TEST_CASE(empty_space_skipping_changes_no_bit_in_either_kernel) {
    const volume v({40, 36, 32}, 0.5);
    const auto tf = load_transfer_function("vorticity", {0, 1});
    const camera cam = view(v.d, 48, 40, 35, 25, 1.5, false);
    for (std::int64_t t : targets()) {
        const forced_target force(t);
        for (int variant = 0; variant < 3; ++variant) {  // scalar, SIMD walked, SIMD direct
            const kernel_kind k = variant == 0 ? kernel_kind::scalar : kernel_kind::simd;
            render_options o = with({1.0, true, 0.98}, k, true);
            o.march = variant == 1 ? render_options::simd_march::walked : render_options::simd_march::direct;
            image skipping, marching;
            const auto a = render_brick(v.b, cam, tf, o, skipping);
            o.skip_empty = false;
            const auto b = render_brick(v.b, cam, tf, o, marching);
            BOOST_TEST_CONTEXT(hwy::TargetName(t) << (variant == 0 ? " scalar" : variant == 1 ? " simd walked" : " simd direct")) {
                BOOST_TEST(a.skipped > 0u);
                BOOST_TEST(b.skipped == 0u);
                BOOST_TEST(coverage(skipping) > 0.5);
                BOOST_TEST(std::memcmp(skipping.rgba.data(), marching.rgba.data(), skipping.rgba.size() * sizeof(float)) == 0);
            }
        }
    }
}

BOOST_AUTO_TEST_CASE(blocked_and_linear_voxel_order_give_the_same_bits_in_both_kernels) {
    // The order only moves the words: both kernels read the same words whichever the order, on a
    // volume whose sides are not multiples of the 8^3 blocks, and on bricks of a decomposition.
    const dims3 d{37, 29, 23};
    const auto field = testing::vortex_rings(d, 0.25);
    const auto tf = load_transfer_function("vorticity", {0, 1});
    const camera cam = view(d, 61, 47, 35, 25, 1.2, false);
    const decomposition dec = decompose(d, 3);
    for (int i = 0; i < dec.size(); ++i) {
        const box3 db = dec.data_box(i), core = dec.cores[static_cast<std::size_t>(i)];
        const auto raw = testing::extract(field, d, db);
        const brick blocked = init_brick(raw, scalar_type::f32, db, core, d, {0, 1}, voxel_order::blocked);
        const brick linear = init_brick(raw, scalar_type::f32, db, core, d, {0, 1}, voxel_order::linear);
        BOOST_TEST(blocked.blocked);
        BOOST_TEST(!linear.blocked);
        check_kernels_agree(blocked, cam, tf, {1.0, true, 0.98}, "blocked order, brick " + std::to_string(i));
        for (std::int64_t t : targets()) {
            const forced_target force(t);
            for (kernel_kind k : {kernel_kind::scalar, kernel_kind::simd}) {
                image a, b;
                render_brick(blocked, cam, tf, with({1.0, true, 0.98}, k), a);
                render_brick(linear, cam, tf, with({1.0, true, 0.98}, k), b);
                BOOST_TEST_CONTEXT("brick " << i << " at " << hwy::TargetName(t) << (k == kernel_kind::simd ? " simd" : " scalar")) {
                    BOOST_TEST(coverage(a) > 0.1);
                    BOOST_TEST(std::memcmp(a.rgba.data(), b.rgba.data(), a.rgba.size() * sizeof(float)) == 0);
                }
            }
        }
    }
}

render_options preintegrated(double step, bool shaded, double ert, bool jitter = true) {
    render_options o{step, shaded, ert};
    o.preintegrated = true;
    o.jitter = jitter;
    return o;
}

BOOST_AUTO_TEST_CASE(preintegrated_simd_equals_scalar_at_every_target) {
    const volume v({37, 29, 23});
    const auto tf = load_transfer_function("vorticity", {0, 1});
    for (double ert : {1.0, 0.98})
        for (bool shaded : {true, false})
            for (bool jitter : {true, false})
                check_kernels_agree(v.b, view(v.d, 61, 47, 35, 25, 1.2, false), tf, preintegrated(1.0, shaded, ert, jitter),
                                    "preintegrated, ert " + std::to_string(ert) + (shaded ? " shaded" : " unshaded") +
                                        (jitter ? " jittered" : ""));
    check_kernels_agree(v.b, view(v.d, 33, 31, 215, -30, 0.55, false), tf, preintegrated(0.37, true, 0.98), "preintegrated, step 0.37");
    check_kernels_agree(v.b, view(v.d, 33, 31, 60, 20, 0.15, false), tf, preintegrated(1.0, true, 0.98), "preintegrated, eye inside");
    check_kernels_agree(v.b, view(v.d, 35, 29, 0, 0, 2, true), tf, preintegrated(1.0, true, 1.0, false), "preintegrated, ortho along -x");
    check_kernels_agree(v.b, view(v.d, 41, 37, 35, 25, 1.2, false), tf, preintegrated(2.0, true, 0.98), "preintegrated, step 2");
    auto fv = preintegrated(1.0, true, 0.98);
    fv.gradients = render_options::gradient_source::from_values;
    check_kernels_agree(v.b, view(v.d, 61, 47, 35, 25, 1.2, false), tf, fv, "preintegrated, gradients from values");
    const volume thin({19, 17, 1});
    check_kernels_agree(thin.b, view(thin.d, 29, 27, 20, 60, 2, false), load_transfer_function("grayscale", {0, 1}),
                        preintegrated(0.5, true, 1.0), "preintegrated, 1 voxel thick");
}

// The front value computed after a skip and the one carried over from the previous sample are
// the same bits, and a segment is skipped only when both its ends are invisible.
BOOST_AUTO_TEST_CASE(preintegrated_empty_space_skipping_changes_no_bit_in_either_kernel) {
    const volume v({80, 72, 64}, 0.5);  // for steps over a voxel, cells must be clear with all 26 neighbours
    const auto tf = load_transfer_function("vorticity", {0, 1});
    const camera cam = view(v.d, 48, 40, 35, 25, 1.5, false);
    for (double step : {1.0, 0.6, 2.0, 5.0})
        for (std::int64_t t : targets()) {
            const forced_target force(t);
            for (int variant = 0; variant < 3; ++variant) {  // scalar, SIMD walked, SIMD direct
                const kernel_kind k = variant == 0 ? kernel_kind::scalar : kernel_kind::simd;
                render_options o = with(preintegrated(step, true, 0.98), k, true);
                o.march = variant == 1 ? render_options::simd_march::walked : render_options::simd_march::direct;
                image skipping, marching;
                const auto a = render_brick(v.b, cam, tf, o, skipping);
                o.skip_empty = false;
                const auto b = render_brick(v.b, cam, tf, o, marching);
                BOOST_TEST_CONTEXT("step " << step << " at " << hwy::TargetName(t)
                                           << (variant == 0 ? " scalar" : variant == 1 ? " simd walked" : " simd direct")) {
                    BOOST_TEST(a.skipped > 0u);
                    BOOST_TEST(b.skipped == 0u);
                    BOOST_TEST(coverage(skipping) > 0.5);
                    BOOST_TEST(std::memcmp(skipping.rgba.data(), marching.rgba.data(), skipping.rgba.size() * sizeof(float)) == 0);
                }
            }
        }
}

BOOST_AUTO_TEST_CASE(preintegrated_bricks_of_a_decomposition_agree_between_kernels) {
    // A brick's first owned sample takes its front value from the ghost layer.
    const dims3 d{37, 29, 23};
    const auto field = testing::vortex_rings(d, 0.25);
    const auto tf = load_transfer_function("vorticity", {0, 1});
    const camera cam = view(d, 61, 47, 35, 25, 1.2, false);
    const decomposition dec = decompose(d, 3);
    for (int i = 0; i < dec.size(); ++i) {
        const box3 db = dec.data_box(i), core = dec.cores[static_cast<std::size_t>(i)];
        const brick br = init_brick(testing::extract(field, d, db), scalar_type::f32, db, core, d, {0, 1}, voxel_order::blocked);
        check_kernels_agree(br, cam, tf, preintegrated(1.0, true, 0.98), "preintegrated, blocked brick " + std::to_string(i));
    }
}

// No operation of either kernel's shading goes subnormal. Each one costs about a hundred cycles on
// x86 (microcode), and nothing in a frame shows them: the specular power of lanes masked off
// (ndl <= 0.25) went subnormal in every SIMD step until session 8, 8 % of the default scene's ray
// cast. The underflow flag is raised by any tiny inexact result, so the test sees them without a
// clock. Plain and pre-integrated sampling, both marches, every target.
BOOST_AUTO_TEST_CASE(shading_in_either_kernel_computes_no_subnormal_number) {
    const volume v({37, 29, 23});
    const camera cam = view(v.d, 61, 47, 35, 25, 1.2, false);
    auto check = [&](const char* map, bool pre, kernel_kind k, render_options::simd_march march, std::int64_t t) {
        render_options o = pre ? preintegrated(1.0, true, 0.98) : render_options{1.0, true, 0.98};
        o.kernel = k;
        o.march = march;
        const auto tf = load_transfer_function(map, {0, 1});
        image out;
        render_brick(v.b, cam, tf, o, out);  // once, so that tables built on first use are not in the next
        std::feclearexcept(FE_ALL_EXCEPT);
        render_brick(v.b, cam, tf, o, out);
        const bool underflow = std::fetestexcept(FE_UNDERFLOW) != 0;
        BOOST_TEST_CONTEXT(map << (pre ? ", preintegrated" : ", plain") << " at " << hwy::TargetName(t)
                               << (k == kernel_kind::scalar ? ", scalar" : ", simd")
                               << (march == render_options::simd_march::walked ? ", walked" : ", direct")) {
            BOOST_TEST(coverage(out) > 0.5);
            BOOST_TEST(!underflow);
        }
    };
    for (std::int64_t t : targets()) {
        const forced_target force(t);
        for (const char* map : {"vorticity", "grayscale"})
            for (bool pre : {false, true}) {
                check(map, pre, kernel_kind::scalar, render_options::simd_march::automatic, t);
                for (const auto march : {render_options::simd_march::walked, render_options::simd_march::direct})
                    check(map, pre, kernel_kind::simd, march, t);
            }
    }
}

BOOST_AUTO_TEST_CASE(a_raised_stop_flag_ends_the_call_before_it_casts_and_says_so) {
    const volume v({20, 20, 20});
    const auto tf = load_transfer_function("vorticity", {0, 1});
    std::atomic<bool> stop{true};
    for (kernel_kind k : {kernel_kind::scalar, kernel_kind::simd}) {
        render_options o{1.0, true, 0.98};
        o.kernel = k;
        o.stop = &stop;
        image out;
        const auto st = render_brick(v.b, view(v.d, 32, 32, 35, 25, 2, false), tf, o, out);
        BOOST_TEST(st.stopped);
        BOOST_TEST(st.rays == 0u);
        BOOST_TEST(coverage(out) == 0.0);
        stop = false;
        const auto go = render_brick(v.b, view(v.d, 32, 32, 35, 25, 2, false), tf, o, out);
        BOOST_TEST(!go.stopped);
        BOOST_TEST(go.rays > 0u);
        stop = true;
    }
}

BOOST_AUTO_TEST_SUITE_END()
