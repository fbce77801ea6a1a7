// The ray caster against a plain double-precision ray marcher written from the definitions:
// no lookup table, no macro cells, no ownership search.
#include <boost/test/unit_test.hpp>

#include <cmath>

#include "render/raycast.hpp"
#include "render/testing_fields.hpp"

using namespace tvvr;
using namespace tvvr::render;

namespace {

// Samples at t0 + k * step exactly (no per-pixel jitter): the analytic answers below count them.
render_options unjittered(double step, bool shaded, double ert) {
    render_options o{step, shaded, ert};
    o.jitter = false;
    return o;
}

double trilinear(const std::vector<float>& f, dims3 d, const double p[3]) {
    std::int64_t i[3];
    double w[3];
    for (int a = 0; a < 3; ++a) {
        const double q = std::clamp(p[a], 0.0, static_cast<double>(d[a] - 1));
        i[a] = std::min(static_cast<std::int64_t>(q), std::max<std::int64_t>(d[a] - 2, 0));
        w[a] = q - static_cast<double>(i[a]);
    }
    double v = 0;
    for (int c = 0; c < 8; ++c) {
        const std::int64_t x = std::min(i[0] + (c & 1), d.x - 1), y = std::min(i[1] + ((c >> 1) & 1), d.y - 1),
                           z = std::min(i[2] + ((c >> 2) & 1), d.z - 1);
        const double wt = ((c & 1) ? w[0] : 1 - w[0]) * (((c >> 1) & 1) ? w[1] : 1 - w[1]) * (((c >> 2) & 1) ? w[2] : 1 - w[2]);
        v += wt * f[static_cast<std::size_t>(x + d.x * (y + d.y * z))];
    }
    return v;
}

// Front-to-back over samples t0 + k * step inside the volume box, unshaded.
std::array<double, 4> reference_pixel(const std::vector<float>& f, dims3 d, const camera& cam, const transfer_function& tf,
                                      double step, int px, int py) {
    const ray r = cam.ray_through(px, py);
    double t_in = -1e300, t_out = 1e300;
    for (int a = 0; a < 3; ++a) {
        if (r.dir[a] == 0) {
            if (r.origin[a] < 0 || r.origin[a] > static_cast<double>(d[a] - 1)) return {0, 0, 0, 0};
            continue;
        }
        double t1 = (0 - r.origin[a]) / r.dir[a], t2 = (static_cast<double>(d[a] - 1) - r.origin[a]) / r.dir[a];
        if (t1 > t2) std::swap(t1, t2);
        t_in = std::max(t_in, t1);
        t_out = std::min(t_out, t2);
    }
    if (!cam.ortho) t_in = std::max(t_in, 0.0);
    std::array<double, 4> acc{0, 0, 0, 0};
    for (double t = t_in; t <= t_out; t += step) {
        const double p[3] = {r.origin[0] + t * r.dir[0], r.origin[1] + t * r.dir[1], r.origin[2] + t * r.dir[2]};
        const auto c = tf.evaluate(std::clamp(trilinear(f, d, p), 0.0, 1.0));
        const double a = 1 - std::pow(1 - c[3], step);
        for (int i = 0; i < 3; ++i) acc[static_cast<std::size_t>(i)] += (1 - acc[3]) * a * c[static_cast<std::size_t>(i)];
        acc[3] += (1 - acc[3]) * a;
    }
    return acc;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(reference)

BOOST_AUTO_TEST_CASE(unshaded_frames_match_a_plain_double_precision_ray_marcher) {
    const dims3 d{48, 40, 36};
    const auto field = testing::vortex_rings(d);
    const brick b = init_brick(testing::extract(field, d, box3::whole(d)), scalar_type::f32, box3::whole(d), box3::whole(d), d, {0, 1});
    const auto tf = load_transfer_function("vorticity", {0, 1});
    for (double step : {1.0, 0.7}) {
        for (bool ortho : {false, true}) {
            camera_params p;
            p.width = p.height = 48;
            p.ortho = ortho;
            p.azimuth_deg = 120;
            p.elevation_deg = -20;
            const camera cam = make_camera(p, d, {1, 1, 1}, 0);
            image out;
            render_brick(b, cam, tf, unjittered(step, false, 1.0), out);
            double worst = 0, covered = 0;
            for (int y = 0; y < p.height; y += 2)
                for (int x = 0; x < p.width; x += 2) {
                    const auto ref = reference_pixel(field, d, cam, tf, step, x, y);
                    covered += ref[3];
                    for (int c = 0; c < 4; ++c)
                        worst = std::max(worst, std::abs(ref[static_cast<std::size_t>(c)] -
                                                         out.rgba[4 * (static_cast<std::size_t>(y) * 48 + static_cast<std::size_t>(x)) + static_cast<std::size_t>(c)]));
                }
            BOOST_TEST_CONTEXT("step " << step << (ortho ? ", orthographic" : ", perspective")) {
                BOOST_TEST(covered > 5.0);  // the oracle sees the rings
                // The 1024-entry table departs from the piecewise-linear function near its points.
                BOOST_TEST(worst < 2e-4);  // measured about 4e-5
            }
        }
    }
}

BOOST_AUTO_TEST_SUITE_END()
