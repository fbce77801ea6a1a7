// tvvr-bench render: one frame of an analytic 128^3 field: the kernels at every instruction set
// (scalar reference against SIMD, forced through the dispatch), then by node count (the paper's
// Table 1), and optionally the image error of 1-voxel steps against fine steps; or (--sizes) the
// cost per sample at volume sizes up to 1024^3.
#include <hwy/targets.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <memory>
#include <string>
#include <vector>

#include "bench_common.hpp"
#include "composite/in_memory.hpp"
#include "composite/visibility.hpp"
#include "output/frame.hpp"
#include "render/preintegration.hpp"
#include "render/raycast.hpp"
#include "render/testing_fields.hpp"
#include "volume/decompose.hpp"

namespace tvvr::bench {
namespace {

using kernel_kind = render::render_options::kernel_kind;

struct render_bench_options {
    std::string csv;
    int size = 128;
    int image = 256;
    int max_nodes = 8;
    int repeats = 5;
    bool shaded = true;
    double step = 1.0;
    double ert = 0.98;
    bool jitter = true;  // as render_options (the default since issue 12)
    std::string png;
    std::string quality_csv;
    double distance = 2.0;
    double azimuth = 35.0, elevation = 25.0;
    std::string tf = "vorticity";
    int preint_size = 256;      // the pre-integrated table's side (render_options::preint_table_size)
    bool quality_only = false;  // only the --quality-csv table
    std::vector<std::string> isa;  // only these instruction sets (Highway's target names); empty: all
    std::vector<std::string> kernels;  // only these rows of the kernel table (scalar, simd, ...); empty: all
    std::vector<int> sizes;            // --sizes: only the volume-size table, at these edges
    int size_nodes = 2;                // its bricks: the decomposition of this many nodes
    std::string size_type = "f32";     // its voxels: f32 or u8
    std::string size_order = "linear"; // its bricks' voxel order: linear or blocked
};

// CPU time of this thread: on a machine shared with other work, wall time measures the neighbours.
double cpu_s() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

const char* strategy_name(composite::strategy s) { return s == composite::strategy::binary_swap ? "binary-swap" : "direct-send"; }

constexpr const char* header =
    "isa,loop,volume,image,nodes,strategy,shaded,step,ert,jitter,repeats,"
    "init_cpu_ms_median,init_cpu_ms_spread,init_max_node_cpu_ms,"
    "raycast_cpu_ms_median,raycast_cpu_ms_spread,raycast_max_node_cpu_ms,"
    "composite_cpu_ms_median,composite_cpu_ms_spread,composite_bytes_sent,"
    "rays,samples,ray_steps,samples_per_s_per_core,ray_steps_per_s_per_core,raycast_speedup_vs_scalar";

struct scene {
    dims3 d;
    std::vector<float> field;
    render::transfer_function tf;
    render::camera cam;
    render::render_options ro;
};

// Each (instruction set, kernel) on one brick: scalar and SIMD alternate within every repeat, so a
// change in the machine's load falls on both.
constexpr const char* kernel_names[] = {"scalar", "simd", "simd-gradients-from-values", "simd-blocked-order", "scalar-blocked-order"};

void kernels_table(const render_bench_options& o, const scene& s, csv_writer& csv) {
    const auto raw = render::testing::extract(s.field, s.d, box3::whole(s.d));
    std::printf("%-8s %-7s %9s %9s %12s %13s %8s\n", "isa", "kernel", "init_ms", "cast_ms", "Msamples/s", "Msteps/s", "speedup");
    for (std::int64_t target : hwy::SupportedAndGeneratedTargets()) {
        if (!o.isa.empty() && std::find(o.isa.begin(), o.isa.end(), std::string(hwy::TargetName(target))) == o.isa.end())
            continue;
        hwy::SetSupportedTargetsForTest(target);
        render::brick b;
        tvvr::image out, first;
        // 0: scalar, 1: SIMD, 2: SIMD with gradients from the values (the on-the-fly experiment),
        // 3 and 4: SIMD and scalar with the voxel words in 8^3 blocks instead of linear order
        constexpr int variants = 5;
        auto wanted = [&](int which) {
            return o.kernels.empty() || std::find(o.kernels.begin(), o.kernels.end(), std::string(kernel_names[which])) != o.kernels.end();
        };
        std::vector<double> init[variants], cast[variants];
        render::render_stats st[variants];
        double max_diff = 0;
        for (int rep = 0; rep < o.repeats + 1; ++rep) {
            for (int j = 0; j < variants; ++j) {
                const int which = (rep + j) % variants;  // rotate which variant goes first
                if (!wanted(which)) continue;
                auto ro = s.ro;
                ro.kernel = which == 0 || which == 4 ? kernel_kind::scalar : kernel_kind::simd;
                if (which == 2) ro.gradients = render::render_options::gradient_source::from_values;
                const auto order = which >= 3 ? render::voxel_order::blocked : render::voxel_order::linear;
                const double t0 = cpu_s();
                render::init_brick(b, raw, scalar_type::f32, box3::whole(s.d), box3::whole(s.d), s.d, {0, 1}, order);
                const double t1 = cpu_s();
                st[which] = render::render_brick(b, s.cam, s.tf, ro, out);
                const double t2 = cpu_s();
                if (rep == 0) {  // warm-up; the frames of 0 and 2 give the experiment's image difference
                    if (which == 0) first = out;
                    continue;
                }
                init[which].push_back((t1 - t0) * 1e3);
                cast[which].push_back((t2 - t1) * 1e3);
            }
            if (rep == 0) {
                auto ro = s.ro;
                render::init_brick(b, raw, scalar_type::f32, box3::whole(s.d), box3::whole(s.d), s.d, {0, 1});
                ro.gradients = render::render_options::gradient_source::from_values;
                render::render_brick(b, s.cam, s.tf, ro, out);
                for (std::size_t i = 0; i < out.rgba.size() && i < first.rgba.size(); ++i)
                    max_diff = std::max(max_diff, static_cast<double>(std::abs(out.rgba[i] - first.rgba[i])));
            }
        }
        const double scalar_ms = cast[0].empty() ? std::nan("") : summarize(cast[0]).median;
        for (int which = 0; which < variants; ++which) {
            if (!wanted(which)) continue;
            const stats is = summarize(init[which]), cs = summarize(cast[which]);
            const double sps = static_cast<double>(st[which].samples) / (cs.median / 1e3);
            const double steps = static_cast<double>(st[which].samples + st[which].skipped);
            const double speedup = scalar_ms / cs.median;
            const char* kname = kernel_names[which];
            char row[1024];
            std::snprintf(row, sizeof row,
                          "%s,%s,%d^3,%dx%d,1,direct-send,%d,%g,%g,%d,%d,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,0,0,0,%llu,%llu,%llu,%.4g,%.4g,%.3f",
                          hwy::TargetName(target), kname, o.size, o.image, o.image, o.shaded ? 1 : 0, o.step, o.ert,
                          o.jitter ? 1 : 0, o.repeats, is.median, is.spread(), is.median, cs.median, cs.spread(), cs.median,
                          static_cast<unsigned long long>(st[which].rays), static_cast<unsigned long long>(st[which].samples),
                          static_cast<unsigned long long>(steps), sps, steps / (cs.median / 1e3), speedup);
            csv.row(row);
            std::printf("%-8s %-7s %9.2f %9.2f %12.1f %13.1f %8.2f%s\n", hwy::TargetName(target),
                        which == 2 ? "simd-gv" : which == 3 ? "simd-blk" : which == 4 ? "scal-blk" : kname,
                        is.median, cs.median, sps / 1e6, steps / (cs.median / 1e3) / 1e6, speedup,
                        which == 2 ? ("  (max difference to precomputed gradients " + std::to_string(max_diff) + ")").c_str() : "");
        }
    }
    hwy::SetSupportedTargetsForTest(0);
}

// Times are thread CPU times. Every brick is initialized and ray-cast in turn on this one core: per-node times are what a
// node of a group would spend, their maximum is the frame's critical path, their sum the work. SIMD at the CPU's best target.
void nodes_table(const render_bench_options& o, const scene& s, csv_writer& csv) {
    const char* isa = hwy::TargetName(hwy::SupportedAndGeneratedTargets().front());
    std::printf("%5s %-12s %10s %10s %10s %10s %12s %14s\n", "nodes", "strategy", "init_ms", "init_max", "cast_ms",
                "cast_max", "comp_ms", "bytes_sent");
    for (int n = 1; n <= o.max_nodes; ++n) {
        const decomposition dec = decompose(s.d, n);
        std::vector<std::vector<std::byte>> raw;
        for (int i = 0; i < n; ++i) raw.push_back(render::testing::extract(s.field, s.d, dec.data_box(i)));
        const auto order = composite::visibility_order(dec, {s.cam.ortho, s.cam.eye, s.cam.forward});
        std::vector<composite::strategy> kinds{composite::strategy::direct_send};
        if ((n & (n - 1)) == 0 && n > 1) kinds.insert(kinds.begin(), composite::strategy::binary_swap);

        std::vector<double> init_total, cast_total, init_max, cast_max;
        std::vector<tvvr::image> partials(static_cast<std::size_t>(n));
        std::vector<render::brick> bricks(static_cast<std::size_t>(n));  // kept across repeats, as a node keeps its brick
        render::render_stats st;
        for (int rep = 0; rep < o.repeats + 1; ++rep) {  // the first run warms caches and pages, not counted
            double it = 0, ct = 0, im = 0, cm = 0;
            render::render_stats sum;
            for (int i = 0; i < n; ++i) {
                auto& b = bricks[static_cast<std::size_t>(i)];
                const double t0 = cpu_s();
                render::init_brick(b, raw[static_cast<std::size_t>(i)], scalar_type::f32, dec.data_box(i),
                                   dec.cores[static_cast<std::size_t>(i)], s.d, {0, 1});
                const double t1 = cpu_s();
                const auto bs = render::render_brick(b, s.cam, s.tf, s.ro, partials[static_cast<std::size_t>(i)]);
                const double t2 = cpu_s();
                it += t1 - t0;
                ct += t2 - t1;
                im = std::max(im, t1 - t0);
                cm = std::max(cm, t2 - t1);
                sum.rays += bs.rays;
                sum.samples += bs.samples;
                sum.skipped += bs.skipped;
            }
            if (rep == 0) continue;
            init_total.push_back(it * 1e3);
            cast_total.push_back(ct * 1e3);
            init_max.push_back(im * 1e3);
            cast_max.push_back(cm * 1e3);
            st = sum;
        }
        const stats is = summarize(init_total), cs = summarize(cast_total);
        const stats imx = summarize(init_max), cmx = summarize(cast_max);
        for (auto kind : kinds) {
            std::vector<double> comp;
            composite::exchange_record rec;
            tvvr::image frame;
            const auto sched = composite::make_schedule(kind, order, static_cast<std::int64_t>(o.image) * o.image);
            for (int rep = 0; rep < o.repeats + 1; ++rep) {
                const double t0 = cpu_s();
                frame = composite::run_in_memory(sched, partials, &rec);
                const double t1 = cpu_s();
                if (rep > 0) comp.push_back(n == 1 ? 0.0 : (t1 - t0) * 1e3);  // includes copying the partials in
            }
            const stats ks = summarize(comp);
            const double sps = static_cast<double>(st.samples) / (cs.median / 1e3);
            const double steps = static_cast<double>(st.samples + st.skipped);
            char row[1024];
            std::snprintf(row, sizeof row,
                          "%s,simd,%d^3,%dx%d,%d,%s,%d,%g,%g,%d,%d,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%llu,%llu,%llu,%llu,%.4g,%.4g,",
                          isa, o.size, o.image, o.image, n, strategy_name(kind), o.shaded ? 1 : 0, o.step, o.ert, o.jitter ? 1 : 0,
                          o.repeats, is.median, is.spread(), imx.median, cs.median, cs.spread(), cmx.median, ks.median, ks.spread(),
                          static_cast<unsigned long long>(rec.bytes_sent), static_cast<unsigned long long>(st.rays),
                          static_cast<unsigned long long>(st.samples), static_cast<unsigned long long>(steps), sps,
                          steps / (cs.median / 1e3));
            csv.row(row);
            std::printf("%5d %-12s %10.2f %10.2f %10.2f %10.2f %12.3f %14llu\n", n, strategy_name(kind), is.median, imx.median,
                        cs.median, cmx.median, ks.median, static_cast<unsigned long long>(rec.bytes_sent));
            if (n == 1 && !o.png.empty()) output::write_png(o.png, frame, {0.06f, 0.06f, 0.08f});
        }
    }
}

// The error of coarse steps for every --sampling mode against a 1/8-voxel-step unjittered frame:
// RMS and maximum over all channels, and the RMS of the error's low frequencies (4x4 pixel means),
// where the wood-grain rings of unjittered steps live while jitter's noise averages out; and the
// ray-cast time of each (the pre-integrated table is built once, before the timed repeats).
void quality_table(const render_bench_options& o, const scene& s) {
    const auto raw = render::testing::extract(s.field, s.d, box3::whole(s.d));
    render::brick b;
    render::init_brick(b, raw, scalar_type::f32, box3::whole(s.d), box3::whole(s.d), s.d, {0, 1});
    auto ro = s.ro;
    ro.step_voxels = 0.125;
    render::set_sampling(ro, render::sampling_mode::plain);
    ro.preint_table_size = o.preint_size;
    tvvr::image ref;
    render::render_brick(b, s.cam, s.tf, ro, ref);
    // The table's build time, per size (what a frame with a new map pays once).
    for (int n : {o.preint_size}) {
        std::vector<double> ms;
        for (int rep = 0; rep < std::max(3, o.repeats); ++rep) {
            const double t0 = cpu_s();
            const auto t = render::make_preint_table(s.tf, 1.0, n);
            ms.push_back((cpu_s() - t0) * 1e3);
            if (t.entries.empty()) std::abort();
        }
        std::printf("pre-integrated table %dx%d: built in %.2f ms (median of %zu)\n", n, n, summarize(ms).median, ms.size());
    }
    csv_writer csv(o.quality_csv, "volume,image,tf,shaded,ert,azimuth,elevation,step,sampling,preint_size,reference_step,rms_error,"
                                  "max_error,rms_error_4x4_means,raycast_cpu_ms");
    std::printf("%6s %22s %12s %12s %14s %9s\n", "step", "sampling", "rms", "max", "rms_4x4_means", "cast_ms");
    for (double step : {1.0, 2.0, 0.5})
        for (auto mode : {render::sampling_mode::plain, render::sampling_mode::jitter, render::sampling_mode::preintegrated,
                          render::sampling_mode::preintegrated_jitter}) {
            ro.step_voxels = step;
            render::set_sampling(ro, mode);
            tvvr::image img;
            render::render_brick(b, s.cam, s.tf, ro, img);  // warm-up (and the table)
            std::vector<double> ms;
            for (int rep = 0; rep < o.repeats; ++rep) {
                const double t0 = cpu_s();
                render::render_brick(b, s.cam, s.tf, ro, img);
                ms.push_back((cpu_s() - t0) * 1e3);
            }
            double sq = 0, mx = 0, sq4 = 0;
            for (std::size_t i = 0; i < img.rgba.size(); ++i) {
                const double e = img.rgba[i] - ref.rgba[i];
                sq += e * e;
                mx = std::max(mx, std::abs(e));
            }
            const int w4 = img.width / 4, h4 = img.height / 4;
            for (int by = 0; by < h4; ++by)
                for (int bx = 0; bx < w4; ++bx)
                    for (int c = 0; c < 4; ++c) {
                        double e = 0;
                        for (int y = 4 * by; y < 4 * by + 4; ++y)
                            for (int x = 4 * bx; x < 4 * bx + 4; ++x) {
                                const std::size_t i = 4 * (static_cast<std::size_t>(y) * static_cast<std::size_t>(img.width) + static_cast<std::size_t>(x)) + static_cast<std::size_t>(c);
                                e += img.rgba[i] - ref.rgba[i];
                            }
                        sq4 += (e / 16) * (e / 16);
                    }
            const double rms = std::sqrt(sq / static_cast<double>(img.rgba.size()));
            const double rms4 = std::sqrt(sq4 / std::max(1.0, 4.0 * w4 * h4));
            const double cast = summarize(ms).median;
            const std::string name(name_in(render::sampling_names, mode));
            char row[640];
            std::snprintf(row, sizeof row, "%d^3,%dx%d,%s,%d,%g,%g,%g,%g,%s,%d,0.125,%.6g,%.6g,%.6g,%.3f", o.size, o.image, o.image,
                          o.tf.c_str(), o.shaded ? 1 : 0, o.ert, o.azimuth, o.elevation, step, name.c_str(), o.preint_size, rms, mx,
                          rms4, cast);
            csv.row(row);
            std::printf("%6g %22s %12.6f %12.6f %14.6f %9.2f\n", step, name.c_str(), rms, mx, rms4, cast);
        }
}

// The same vortex rings at every volume size: the 128^3 field resampled trilinearly onto N^3
// (voxel centres at the same relative positions), so the scene, its opacity and the framing are
// the same at every size and only the voxels per ray change. Generated per brick: a 1024^3 field
// is never whole in memory, and the analytic field itself would take minutes to sample there.
struct resampled_field {
    dims3 base_dims{128, 128, 128};
    std::vector<float> base = render::testing::vortex_rings(base_dims);
    std::int64_t n;
    // Per axis and voxel: the base index below it and the weight of the one above.
    std::vector<std::int64_t> i0;
    std::vector<float> w;
    explicit resampled_field(std::int64_t edge) : n(edge), i0(static_cast<std::size_t>(edge)), w(static_cast<std::size_t>(edge)) {
        const double scale = static_cast<double>(base_dims.x - 1) / static_cast<double>(std::max<std::int64_t>(edge - 1, 1));
        for (std::int64_t x = 0; x < edge; ++x) {
            const double p = static_cast<double>(x) * scale;
            const auto i = std::min<std::int64_t>(static_cast<std::int64_t>(p), base_dims.x - 2);
            i0[static_cast<std::size_t>(x)] = i;
            w[static_cast<std::size_t>(x)] = static_cast<float>(p - static_cast<double>(i));
        }
    }
    float at(std::int64_t x, std::int64_t y, std::int64_t z) const {
        const auto ux = static_cast<std::size_t>(x), uy = static_cast<std::size_t>(y), uz = static_cast<std::size_t>(z);
        const std::int64_t bx = i0[ux], by = i0[uy], bz = i0[uz];
        const float fx = w[ux], fy = w[uy], fz = w[uz];
        auto v = [&](std::int64_t a, std::int64_t b, std::int64_t c) {
            return base[static_cast<std::size_t>(a + base_dims.x * (b + base_dims.y * c))];
        };
        auto lerp = [](float a, float b, float t) { return a + (b - a) * t; };
        const float c00 = lerp(v(bx, by, bz), v(bx + 1, by, bz), fx), c10 = lerp(v(bx, by + 1, bz), v(bx + 1, by + 1, bz), fx);
        const float c01 = lerp(v(bx, by, bz + 1), v(bx + 1, by, bz + 1), fx);
        const float c11 = lerp(v(bx, by + 1, bz + 1), v(bx + 1, by + 1, bz + 1), fx);
        return lerp(lerp(c00, c10, fy), lerp(c01, c11, fy), fz);
    }
    // The voxels of box b in `type` (f32, or u8 as round(255 v)), x fastest.
    void box_into(std::vector<std::byte>& out, const box3& b, scalar_type type) const {
        out.resize(static_cast<std::size_t>(b.count()) * scalar_size(type));
        std::size_t i = 0;
        for (std::int64_t z = b.lo[2]; z < b.hi[2]; ++z)
            for (std::int64_t y = b.lo[1]; y < b.hi[1]; ++y)
                for (std::int64_t x = b.lo[0]; x < b.hi[0]; ++x, ++i) {
                    const float f = at(x, y, z);
                    if (type == scalar_type::u8) {
                        out[i] = static_cast<std::byte>(static_cast<std::uint8_t>(std::lround(std::clamp(f, 0.0f, 1.0f) * 255.0f)));
                    } else {
                        std::memcpy(out.data() + i * sizeof(float), &f, sizeof(float));
                    }
                }
    }
};

// Cost per sample against volume size: for each edge N of --sizes, the volume split into the
// bricks of --size-nodes nodes, each brick initialized and ray-cast in turn on this core (thread
// CPU time, as nodes_table), into one brick object reused from brick to brick and repeat to repeat
// (as a node keeps its brick). samples/s/core = the samples of all bricks / their ray-cast time;
// the row's ratio is that rate over the first size's.
void sizes_table(const render_bench_options& o, csv_writer& csv) {
    const char* isa = hwy::TargetName(hwy::SupportedAndGeneratedTargets().front());
    const scalar_type type = o.size_type == "u8" ? scalar_type::u8 : scalar_type::f32;
    const value_range range = type == scalar_type::u8 ? value_range{0, 255} : value_range{0, 1};
    const render::voxel_order order = o.size_order == "blocked" ? render::voxel_order::blocked : render::voxel_order::linear;
    // The CSV's kernel: simd-TYPE, or simd-TYPE-blocked for blocked bricks.
    const std::string kernel = "simd-" + o.size_type + (order == render::voxel_order::blocked ? "-blocked" : "");
    std::printf("%6s %5s %4s %10s %10s %12s %12s %9s %7s\n", "volume", "type", "nodes", "init_ms", "cast_ms", "Msamples",
                "Msamples/s", "vs_first", "GB_brick");
    double first_rate = std::nan("");
    for (int edge : o.sizes) {
        const dims3 d{edge, edge, edge};
        const resampled_field field(edge);
        tvvr::camera_params cp;
        cp.width = cp.height = o.image;
        cp.distance = o.distance;
        cp.azimuth_deg = o.azimuth;
        cp.elevation_deg = o.elevation;
        const render::camera cam = render::make_camera(cp, d, {1, 1, 1}, 0);
        render::render_options ro{o.step, o.shaded, o.ert};
        ro.jitter = o.jitter;
        const render::transfer_function tf = render::load_transfer_function(o.tf, {0, 1});
        const decomposition dec = decompose(d, o.size_nodes);
        render::brick b;
        tvvr::image partial;
        std::vector<std::byte> raw;
        std::vector<double> init_ms, cast_ms;
        render::render_stats st;
        for (int rep = 0; rep < o.repeats + 1; ++rep) {  // the first warms the brick's pages, not counted
            double it = 0, ct = 0;
            render::render_stats sum;
            for (int i = 0; i < dec.size(); ++i) {
                field.box_into(raw, dec.data_box(i), type);
                const double t0 = cpu_s();
                render::init_brick(b, raw, type, dec.data_box(i), dec.cores[static_cast<std::size_t>(i)], d, range, order);
                const double t1 = cpu_s();
                const auto bs = render::render_brick(b, cam, tf, ro, partial);
                const double t2 = cpu_s();
                it += t1 - t0;
                ct += t2 - t1;
                sum.rays += bs.rays;
                sum.samples += bs.samples;
                sum.skipped += bs.skipped;
            }
            if (rep == 0) continue;
            init_ms.push_back(it * 1e3);
            cast_ms.push_back(ct * 1e3);
            st = sum;
        }
        const stats is = summarize(init_ms), cs = summarize(cast_ms);
        const double sps = static_cast<double>(st.samples) / (cs.median / 1e3);
        const double steps = static_cast<double>(st.samples + st.skipped);
        if (std::isnan(first_rate)) first_rate = sps;
        char row[1024];
        std::snprintf(row, sizeof row,
                      "%s,%s,%d^3,%dx%d,%d,none,%d,%g,%g,%d,%d,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,0,0,0,%llu,%llu,%llu,%.4g,%.4g,",
                      isa, kernel.c_str(), edge, o.image, o.image, o.size_nodes, o.shaded ? 1 : 0, o.step, o.ert,
                      o.jitter ? 1 : 0, o.repeats, is.median, is.spread(), is.median / dec.size(), cs.median, cs.spread(),
                      cs.median / dec.size(), static_cast<unsigned long long>(st.rays),
                      static_cast<unsigned long long>(st.samples), static_cast<unsigned long long>(steps), sps,
                      steps / (cs.median / 1e3));
        csv.row(row);
        std::printf("%4d^3 %5s %4d %10.1f %10.1f %12.1f %12.1f %9.3f %7.2f\n", edge, o.size_type.c_str(), o.size_nodes, is.median,
                    cs.median, static_cast<double>(st.samples) / 1e6, sps / 1e6, sps / first_rate,
                    static_cast<double>(b.voxels.size() * sizeof(render::half4)) / 1e9);
        std::fflush(stdout);
    }
}

void run(const render_bench_options& o) {
    if (!o.sizes.empty()) {
        csv_writer csv(o.csv, header);
        sizes_table(o, csv);
        return;
    }
    scene s;
    s.d = dims3{o.size, o.size, o.size};
    s.field = render::testing::vortex_rings(s.d);
    s.tf = render::load_transfer_function(o.tf, {0, 1});
    tvvr::camera_params cp;
    cp.width = cp.height = o.image;
    cp.distance = o.distance;
    cp.azimuth_deg = o.azimuth;
    cp.elevation_deg = o.elevation;
    s.cam = render::make_camera(cp, s.d, {1, 1, 1}, 0);
    s.ro = render::render_options{o.step, o.shaded, o.ert};
    s.ro.jitter = o.jitter;
    s.ro.preint_table_size = o.preint_size;
    if (!o.quality_only) {
        csv_writer csv(o.csv, header);
        kernels_table(o, s, csv);
        nodes_table(o, s, csv);
    }
    if (!o.quality_csv.empty()) quality_table(o, s);
}

}  // namespace

void add_render_bench(CLI::App& app, int& status) {
    auto opt = std::make_shared<render_bench_options>();
    auto* sub = app.add_subcommand("render", "init, ray-cast and composite one frame of an analytic volume: per instruction set "
                                             "(scalar against SIMD), then by node count");
    sub->add_option("--csv", opt->csv, "CSV file to append rows to")->required();
    sub->add_option("--size", opt->size, "volume edge in voxels")->check(CLI::Range(8, 1024));
    sub->add_option("--image", opt->image, "image edge in pixels")->check(CLI::Range(8, 4096));
    sub->add_option("--nodes", opt->max_nodes, "largest node count (1..N)")->check(CLI::Range(1, 64));
    sub->add_option("--repeats", opt->repeats, "measured repeats after one warm-up")->check(CLI::Range(1, 1000));
    sub->add_option("--shaded", opt->shaded, "Blinn-Phong shading (1/0)");
    sub->add_option("--step", opt->step, "sample step in voxels")->check(CLI::PositiveNumber);
    sub->add_option("--ert", opt->ert, "early ray termination threshold (1 disables)")->check(CLI::Range(0.0, 1.0));
    sub->add_option("--jitter", opt->jitter, "per-pixel jittered ray starts (1/0)");
    sub->add_option("--tf", opt->tf, "transfer function preset or ParaView JSON file");
    sub->add_option("--png", opt->png, "also write the single-node frame as PNG");
    sub->add_option("--quality-csv", opt->quality_csv, "also measure the error of steps 1, 2 and 0.5 in every --sampling mode "
                                                       "(plain, jitter, preintegrated, both) against step 0.125, into this CSV");
    sub->add_option("--quality-only", opt->quality_only, "only the --quality-csv table (1/0)");
    sub->add_option("--preint-size", opt->preint_size, "side of the pre-integrated table")->check(CLI::Range(2, 4096));
    sub->add_option("--isa", opt->isa, "only these instruction sets, by Highway's names (AVX3, AVX2, SSE4, SSSE3, EMU128, ...)")
        ->delimiter(',')
        ->check(CLI::Validator(
            [](std::string& name) {
                std::string here;
                for (std::int64_t t : hwy::SupportedAndGeneratedTargets()) {
                    if (name == hwy::TargetName(t)) return std::string();
                    here += std::string(here.empty() ? "" : ", ") + hwy::TargetName(t);
                }
                return name + " is not an instruction set this CPU runs in this build (" + here + ")";
            },
            "ISA"));
    sub->add_option("--kernels", opt->kernels, "only these loops: scalar, simd, simd-gradients-from-values, simd-blocked-order, "
                                               "scalar-blocked-order (the CSV's kernel names)")
        ->delimiter(',')
        ->check(CLI::IsMember(std::vector<std::string>(std::begin(kernel_names), std::end(kernel_names))));
    sub->add_option("--sizes", opt->sizes, "only the table of cost per sample against volume size, at these edges "
                                           "(e.g. 128,256,512,1024: the same vortex rings resampled)")
        ->delimiter(',')
        ->check(CLI::Range(16, 2048));
    sub->add_option("--size-nodes", opt->size_nodes, "--sizes: split each volume into the bricks of this many nodes")
        ->check(CLI::Range(1, 64));
    sub->add_option("--size-type", opt->size_type, "--sizes: the voxels' type, f32 or u8")->check(CLI::IsMember({"f32", "u8"}));
    sub->add_option("--size-order", opt->size_order, "--sizes: the bricks' voxel order, linear (the renderer's default) or blocked (8^3 blocks)")
        ->check(CLI::IsMember({"linear", "blocked"}));
    sub->add_option("--azimuth", opt->azimuth, "camera azimuth in degrees");
    sub->add_option("--elevation", opt->elevation, "camera elevation in degrees");
    sub->add_option("--distance", opt->distance, "camera distance in volume diagonals")->check(CLI::PositiveNumber);
    sub->callback([opt, &status] {
        run(*opt);
        status = 0;
    });
}

}  // namespace tvvr::bench
