// tvvr-bench render: one frame of an analytic 128^3 field by node count (the paper's Table 1).
#include <cstdio>
#include <ctime>
#include <memory>
#include <string>

#include "bench_common.hpp"
#include "composite/in_memory.hpp"
#include "composite/visibility.hpp"
#include "output/frame.hpp"
#include "render/raycast.hpp"
#include "render/testing_fields.hpp"
#include "volume/decompose.hpp"

namespace tvvr::bench {
namespace {

struct render_bench_options {
    std::string csv;
    int size = 128;
    int image = 256;
    int max_nodes = 8;
    int repeats = 5;
    bool shaded = true;
    double step = 1.0;
    double ert = 0.98;
    std::string png;
    double distance = 2.0;
};

// CPU time of this thread: on a machine shared with other work, wall time measures the neighbours.
double cpu_s() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

const char* strategy_name(composite::strategy s) { return s == composite::strategy::binary_swap ? "binary-swap" : "direct-send"; }

// Times are thread CPU times. Every brick is initialized and ray-cast in turn on this one core: per-node times are what a
// node of a group would spend, their maximum is the frame's critical path, their sum the work.
void run(const render_bench_options& o) {
    const dims3 d{o.size, o.size, o.size};
    const auto field = render::testing::vortex_rings(d);
    const auto tf = render::load_transfer_function("vorticity", {0, 1});
    tvvr::camera_params cp;
    cp.width = cp.height = o.image;
    cp.distance = o.distance;
    const auto cam = render::make_camera(cp, d, {1, 1, 1}, 0);
    const render::render_options ro{o.step, o.shaded, o.ert};

    csv_writer csv(o.csv,
                   "volume,image,nodes,strategy,shaded,step,ert,repeats,"
                   "init_cpu_ms_median,init_cpu_ms_spread,init_max_node_cpu_ms,"
                   "raycast_cpu_ms_median,raycast_cpu_ms_spread,raycast_max_node_cpu_ms,"
                   "composite_cpu_ms_median,composite_cpu_ms_spread,composite_bytes_sent,"
                   "samples,ray_steps,samples_per_s_per_core");
    std::printf("%5s %-12s %10s %10s %10s %10s %12s %14s\n", "nodes", "strategy", "init_ms", "init_max", "cast_ms",
                "cast_max", "comp_ms", "bytes_sent");
    for (int n = 1; n <= o.max_nodes; ++n) {
        const decomposition dec = decompose(d, n);
        std::vector<std::vector<std::byte>> raw;
        for (int i = 0; i < n; ++i) raw.push_back(render::testing::extract(field, d, dec.data_box(i)));
        const auto order = composite::visibility_order(dec, {cam.ortho, cam.eye, cam.forward});
        std::vector<composite::strategy> kinds{composite::strategy::direct_send};
        if ((n & (n - 1)) == 0 && n > 1) kinds.insert(kinds.begin(), composite::strategy::binary_swap);

        std::vector<double> init_total, cast_total, init_max, cast_max;
        std::vector<tvvr::image> partials(static_cast<std::size_t>(n));
        std::vector<render::brick> bricks(static_cast<std::size_t>(n));  // kept across repeats, as a node keeps its brick
        render::render_stats st;
        for (int rep = 0; rep < o.repeats + 1; ++rep) {  // the first run warms caches and pages, not counted
            double it = 0, ct = 0, im = 0, cm = 0;
            render::render_stats s;
            for (int i = 0; i < n; ++i) {
                auto& b = bricks[static_cast<std::size_t>(i)];
                const double t0 = cpu_s();
                render::init_brick(b, raw[static_cast<std::size_t>(i)], scalar_type::f32, dec.data_box(i),
                                   dec.cores[static_cast<std::size_t>(i)], d, {0, 1});
                const double t1 = cpu_s();
                const auto bs = render::render_brick(b, cam, tf, ro, partials[static_cast<std::size_t>(i)]);
                const double t2 = cpu_s();
                it += t1 - t0;
                ct += t2 - t1;
                im = std::max(im, t1 - t0);
                cm = std::max(cm, t2 - t1);
                s.samples += bs.samples;
                s.skipped += bs.skipped;
            }
            if (rep == 0) continue;
            init_total.push_back(it * 1e3);
            cast_total.push_back(ct * 1e3);
            init_max.push_back(im * 1e3);
            cast_max.push_back(cm * 1e3);
            st = s;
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
            char row[1024];
            std::snprintf(row, sizeof row, "%d^3,%dx%d,%d,%s,%d,%g,%g,%d,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%llu,%llu,%llu,%.4g",
                          o.size, o.image, o.image, n, strategy_name(kind), o.shaded ? 1 : 0, o.step, o.ert, o.repeats,
                          is.median, is.spread(), imx.median, cs.median, cs.spread(), cmx.median, ks.median, ks.spread(),
                          static_cast<unsigned long long>(rec.bytes_sent), static_cast<unsigned long long>(st.samples),
                          static_cast<unsigned long long>(st.samples + st.skipped), sps);
            csv.row(row);
            std::printf("%5d %-12s %10.2f %10.2f %10.2f %10.2f %12.3f %14llu\n", n, strategy_name(kind), is.median, imx.median,
                        cs.median, cmx.median, ks.median, static_cast<unsigned long long>(rec.bytes_sent));
            if (n == 1 && !o.png.empty()) output::write_png(o.png, frame, {0.06f, 0.06f, 0.08f});
        }
    }
}

}  // namespace

void add_render_bench(CLI::App& app, int& status) {
    auto opt = std::make_shared<render_bench_options>();
    auto* sub = app.add_subcommand("render", "init, ray-cast and composite one frame of an analytic volume, by node count");
    sub->add_option("--csv", opt->csv, "CSV file to append rows to")->required();
    sub->add_option("--size", opt->size, "volume edge in voxels")->check(CLI::Range(8, 1024));
    sub->add_option("--image", opt->image, "image edge in pixels")->check(CLI::Range(8, 4096));
    sub->add_option("--nodes", opt->max_nodes, "largest node count (1..N)")->check(CLI::Range(1, 64));
    sub->add_option("--repeats", opt->repeats, "measured repeats after one warm-up")->check(CLI::Range(1, 1000));
    sub->add_option("--shaded", opt->shaded, "Blinn-Phong shading (1/0)");
    sub->add_option("--step", opt->step, "sample step in voxels")->check(CLI::PositiveNumber);
    sub->add_option("--ert", opt->ert, "early ray termination threshold (1 disables)")->check(CLI::Range(0.0, 1.0));
    sub->add_option("--png", opt->png, "also write the single-node frame as PNG");
    sub->add_option("--distance", opt->distance, "camera distance in volume diagonals")->check(CLI::PositiveNumber);
    sub->callback([opt, &status] {
        run(*opt);
        status = 0;
    });
}

}  // namespace tvvr::bench
