// tvvr-bench paper: redoes the paper's section 5 on this machine. Measured sweeps where P fits
// (and P = 4 with nodes sharing cores), simulations from an extrapolated calibration beyond
// it, the figures as PNG and DIR/report.md that says what was measured where.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "bench_common.hpp"
#include "common/error.hpp"
#include "composite/in_memory.hpp"
#include "composite/visibility.hpp"
#include "model/calibration.hpp"
#include "model/choose.hpp"
#include "pipeline/animator.hpp"
#include "pipeline/auto_partition.hpp"
#include "render/brick.hpp"
#include "render/raycast.hpp"
#include "render/transfer_function.hpp"
#include "volume/bricked.hpp"
#include "volume/decompose.hpp"
#include "volume/series.hpp"
#include "volume/synth.hpp"

namespace tvvr::bench {
namespace {

namespace fs = std::filesystem;

struct paper_options {
    std::string out;
    int size = 64;
    int steps = 48;
    std::string image = "256x256";
    int repeat = 3;
    int max_P = 4;
    double bandwidth = -1;  // < 0: chosen from the measured costs
    bool variants = true;
};

double cpu_s() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// One group size's rendering on one core, brick after brick (thread CPU time, the second of
// two passes): the slowest brick's init + ray cast is the group's critical path; compositing's
// whole work spread over the p nodes.
struct serial_cost {
    int p = 1;
    double init_s = 0, raycast_s = 0, composite_s = 0;
    double total() const { return init_s + raycast_s + composite_s; }
};

serial_cost render_on_one_core(const series& s, int p, const render::camera& cam, const render::transfer_function& tf,
                               value_range range) {
    const std::vector<std::byte> whole = read_step(s, 0);
    const decomposition dec = decompose(s.dims, p);
    std::vector<std::vector<std::byte>> raw;
    for (int i = 0; i < p; ++i) raw.push_back(extract_box(whole, s.dims, s.type, dec.data_box(i)));
    std::vector<render::brick> bricks(static_cast<std::size_t>(p));
    std::vector<tvvr::image> partials(static_cast<std::size_t>(p));
    serial_cost out;
    out.p = p;
    for (int pass = 0; pass < 2; ++pass) {
        double worst = 0, worst_init = 0;
        for (int i = 0; i < p; ++i) {
            const auto u = static_cast<std::size_t>(i);
            const double t0 = cpu_s();
            render::init_brick(bricks[u], raw[u], s.type, dec.data_box(i), dec.cores[u], s.dims, range);
            const double t1 = cpu_s();
            render::render_brick(bricks[u], cam, tf, render::render_options{}, partials[u]);
            const double t2 = cpu_s();
            if (t2 - t0 > worst) {
                worst = t2 - t0;
                worst_init = t1 - t0;
            }
        }
        out.init_s = worst_init;
        out.raycast_s = worst - worst_init;
    }
    if (p > 1) {
        const auto order = composite::visibility_order(dec, {cam.ortho, cam.eye, cam.forward});
        const auto sched = composite::make_schedule(composite::strategy::automatic, order,
                                                    static_cast<std::int64_t>(cam.width) * cam.height);
        double t = 0;
        for (int pass = 0; pass < 2; ++pass) {
            const double t0 = cpu_s();
            (void)composite::run_in_memory(sched, partials);
            t = cpu_s() - t0;
        }
        out.composite_s = t / p;
    }
    return out;
}

std::string f3(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.3f", v);
    return b;
}
std::string f4(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.4f", v);
    return b;
}
std::string pct(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%+.1f%%", 100 * v);
    return b;
}

// A summary that holds only predictions, for the plots of P beyond the machine.
sweep_summary predicted_row(int P, const model::prediction& r, const model::prediction& paper) {
    sweep_summary s;
    s.key.P = P;
    s.key.L = r.L;
    s.group_size = r.group_size;
    s.n = 1;
    s.pred_overall = {r.overall_s, r.overall_s, r.overall_s, 1};
    s.pred_startup = {r.startup_s, r.startup_s, r.startup_s, 1};
    s.pred_interframe = {r.interframe_s, r.interframe_s, r.interframe_s, 1};
    s.paper_overall = {paper.overall_s, paper.overall_s, paper.overall_s, 1};
    return s;
}

void run(const paper_options& po) {
    const double t_begin = now_s();
    const fs::path out(po.out);
    fs::create_directories(out);
    const fs::path data = out / "data";
    const dims3 dims{po.size, po.size, po.size};
    if (!fs::exists(data / "synth_000.nrrd")) {
        std::fprintf(stderr, "paper: writing %d steps of %d^3 f32 to %s\n", po.steps, po.size, data.c_str());
        write_synth_series(data, dims, scalar_type::f32, po.steps);
    }
    const series s = open_series({data.string()});
    const int cores = static_cast<int>(sysconf(_SC_NPROCESSORS_ONLN));
    const machine_info mi = this_machine();

    // 1. What I/O and rendering cost here without a limit: P = 2 calibrated (group sizes 1, 2).
    pipeline::options probe;
    probe.flow.processors = std::min(2, po.max_P);
    probe.io.readahead = 0;
    probe.output.write_frames = false;
    {
        int w = 0, h = 0;
        std::sscanf(po.image.c_str(), "%dx%d", &w, &h);
        probe.view.camera.width = w;
        probe.view.camera.height = h;
    }
    const pipeline::partition_choice free_io = pipeline::choose_partitions(s, probe, model::criterion::overall, 3);
    const model::step_cost c1 = free_io.cal.at(1);
    const double bytes = static_cast<double>(s.voxel_bytes());
    const double t_d = c1.t_io - c1.t_read;
    const double t_g1 = c1.t_or - c1.t_io;
    // Comparable cost, as on the Paragon: one step's disk read as long as a step takes two
    // single-node groups to render (t_read = t_g(1) / 2), so the host just keeps P = 2 one-node
    // groups busy, and a group of two nodes, with its parallelisation penalty, nearly does.
    double bandwidth = po.bandwidth;
    std::string why_bandwidth;
    if (bandwidth < 0) {
        const double want_read = std::max(t_g1 / 2, 1e-3);
        bandwidth = std::max(0.1, std::round(bytes / want_read / 1e6 * 10) / 10);
        why_bandwidth = "chosen so that the disk read t_read = t_g(1) / 2: without a limit one step was read in " +
                        f4(c1.t_read) + " s (page cache) and distributed in " + f4(t_d) +
                        " s, and one node rendered it in t_g(1) = t_or - t_io = " + f4(t_g1) + " s; a read of " +
                        f4(want_read) + " s for the " + std::to_string(static_cast<long long>(bytes)) +
                        " bytes of a step is " + f3(bandwidth) + " MB/s";
    } else {
        why_bandwidth = "given with --io-bandwidth";
    }
    std::fprintf(stderr, "paper: --io-bandwidth %.1f MB/s (%s)\n", bandwidth, why_bandwidth.c_str());

    // 2. Measured sweeps.
    const std::string runs_csv = (out / "sweep.csv").string();
    std::remove(runs_csv.c_str());
    std::vector<sweep_run> runs;
    std::vector<int> Ps;
    for (int P = 1; P <= po.max_P; P *= 2) Ps.push_back(P);
    {
        csv_writer w(runs_csv, sweep_run_header());
        for (int P : Ps) {
            sweep_config cfg;
            cfg.inputs = {data.string()};
            cfg.P = P;
            cfg.bandwidth_mbps = bandwidth;
            cfg.repeat = po.repeat;
            cfg.image = po.image;
            cfg.calibration_csv = (out / ("calibration_P" + std::to_string(P) + ".csv")).string();
            cfg.automatic = P > 1;  // one node has one partitioning
            std::fprintf(stderr, "paper: sweep P = %d%s\n", P, P > cores ? " (nodes share cores)" : "");
            auto r = run_sweep(cfg, &w);
            runs.insert(runs.end(), r.begin(), r.end());
        }
        if (po.variants && po.max_P >= 2) {
            // The paper's future work at P = 2: read-ahead, slices (the paper's broadcast), and no
            // I/O limit (rendering alone decides).
            struct variant {
                int K;
                std::string dist;
                double bw;
            };
            for (const variant& v : {variant{1, "bricks", bandwidth}, variant{0, "slices", bandwidth}, variant{0, "bricks", 0.0}}) {
                if (v.bw == bandwidth && v.K == 0 && v.dist == "bricks") continue;
                sweep_config cfg;
                cfg.inputs = {data.string()};
                cfg.P = 2;
                cfg.readahead = {v.K};
                cfg.distributions = {v.dist};
                cfg.bandwidth_mbps = v.bw;
                cfg.repeat = po.repeat;
                cfg.image = po.image;
                std::fprintf(stderr, "paper: variant P = 2, K = %d, %s, %.1f MB/s\n", v.K, v.dist.c_str(), v.bw);
                auto r = run_sweep(cfg, &w);
                runs.insert(runs.end(), r.begin(), r.end());
            }
        }
    }
    const std::vector<sweep_summary> rows = summarize_sweep(runs);
    {
        const std::string p = (out / "sweep.median.csv").string();
        std::remove(p.c_str());
        csv_writer w(p, sweep_summary_header());
        for (const auto& r : rows) w.row(sweep_summary_fields(r));
    }

    // 3. Beyond the machine: a calibration for group sizes 1..64 from each size's rendering cost
    // measured brick by brick on one core, plus what the real pipeline adds (t_io, and the rest
    // of t_g: receive, deliver, messages), taken from the measured calibration of group size 1.
    const pipeline::resolved_range range = pipeline::resolve_range(s, {});
    const auto tf = render::load_transfer_function("vorticity", range.range);
    const render::camera cam = render::make_camera(probe.view.camera, s.dims, s.spacing, 0);
    std::vector<serial_cost> serial;
    for (int p = 1; p <= 64; p *= 2) serial.push_back(render_on_one_core(s, p, cam, tf, range.range));
    // The measured calibration of the main sweep at group size 1 (median over repeats).
    double m_io = 0, m_or = 0, m_read = 0;
    {
        std::vector<double> io, orr, rd;
        for (const auto& r : runs)
            if (r.key.P == 1 && r.key.K == 0 && r.key.distribution == "bricks" && r.key.bandwidth_mbps == bandwidth) {
                io.push_back(r.cal_t_io);
                orr.push_back(r.cal_t_or);
                rd.push_back(r.cal_t_read);
            }
        m_io = summarize(io).median;
        m_or = summarize(orr).median;
        m_read = summarize(rd).median;
    }
    const double overhead = std::max(0.0, (m_or - m_io) - serial.front().total());
    model::calibration extrapolated;
    for (const auto& sc : serial) extrapolated.set(sc.p, {m_io, m_io + sc.total() + overhead, m_read});
    model::write_calibration_csv(out / "calibration_extrapolated.csv", extrapolated);

    std::vector<sweep_summary> simulated;
    std::ostringstream sim_table;
    {
        const std::string p = (out / "simulated.csv").string();
        std::remove(p.c_str());
        csv_writer w(p, "P,N,L,group_size,overall_s,startup_s,interframe_s,paper_overall_s");
        for (int P : {16, 32, 64}) {
            const int N = P;  // as in the paper: as many volumes as processors
            const auto tv = model::simulate_all_queued(extrapolated, P, N, 0, 1);
            const auto pp = model::predict(extrapolated, P, N, 0);
            const auto& best = model::choose(tv.rows, model::criterion::overall);
            const auto& best_paper = model::choose(pp.rows, model::criterion::overall);
            sim_table << "| " << P << " | ";
            for (std::size_t i = 0; i < tv.rows.size(); ++i) {
                const auto& r = tv.rows[i];
                simulated.push_back(predicted_row(P, r, pp.rows[i]));
                w.row(std::to_string(P) + "," + std::to_string(N) + "," + std::to_string(r.L) + "," +
                      std::to_string(r.group_size) + "," + f4(r.overall_s) + "," + f4(r.startup_s) + "," +
                      f4(r.interframe_s) + "," + f4(pp.rows[i].overall_s));
                sim_table << r.L << ": " << f3(r.overall_s) << (i + 1 < tv.rows.size() ? ", " : "");
            }
            sim_table << " | " << best.L << " (" << pct(best.overall_s / tv.rows.front().overall_s - 1) << " vs L = 1) | "
                      << best_paper.L << " (" << pct(best_paper.overall_s / pp.rows.front().overall_s - 1)
                      << " vs L = 1) |\n";
        }
    }

    // 4. Figures.
    plot_inputs pin;
    pin.measured.clear();
    for (const auto& r : rows)  // the main sweeps only; the variants are tabulated
        if (r.key.K == 0 && r.key.distribution == "bricks" && r.key.bandwidth_mbps == bandwidth) pin.measured.push_back(r);
    pin.simulated = simulated;
    pin.fig6_P = std::min(2, po.max_P);
    {
        char about[256];
        std::snprintf(about, sizeof about, "%d^3 f32, %d steps, image %s, --io-bandwidth %.1f MB/s; %d-core %s", po.size, po.steps,
                      po.image.c_str(), bandwidth, mi.cores, mi.cpu.c_str());
        pin.about = about;
    }
    const std::vector<std::string> pngs = write_plots(out.string(), pin);

    // 5. The report.
    std::ostringstream md;
    md << "# tvvr-bench paper: Chiueh and Ma's section 5 on this machine\n\n";
    md << "Machine: " << mi.cores << " cores, " << mi.cpu << ", Linux " << mi.kernel << ". ";
    md << "Series: " << s.size() << " steps of " << po.size << "^3 f32 (synthetic, `tvvr synth`), image " << po.image
       << ", K = 0 (no read-ahead), bricks, dataflow, no frames written (a frame appears when assembled). "
       << po.repeat << " repeats per configuration, each after its own calibration; medians with [min - max].\n\n";
    md << "I/O limit: **--io-bandwidth " << f3(bandwidth) << " MB/s**, " << why_bandwidth << ".\n\n";
    md << "Predictions: *tvvr* is `model::simulate_queued` (the paper's resources plus the one step a group's inbox "
          "holds, docs/model.md), *paper* is the exact form of (4.3) (corrected); both from the calibration of the same "
          "repeat (all P nodes as L groups of p, 4 steps per group, per group size p), plus the measured set-up time "
          "and the cold first step's extra time. P = " << po.max_P
       << (po.max_P > cores ? " runs more nodes than cores: nodes share cores (the calibration runs all P nodes as L "
                               "groups, so it measures the sharing).\n\n"
                             : ".\n\n");

    md << "## Measured and predicted overall time by L (Figs. 5 and 7)\n\n";
    md << "| P | L | overall (s) | start-up (s) | inter-frame (s) | t_io | t_or | predicted tvvr | error | predicted paper | error |\n";
    md << "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
    double worst = 0;
    for (const auto& r : pin.measured) {
        if (r.key.automatic) continue;
        worst = std::max(worst, std::abs(r.pred_error()));
        md << "| " << r.key.P << " | " << r.key.L << " | " << f3(r.overall.median) << " [" << f3(r.overall.min) << " - "
           << f3(r.overall.max) << "] | " << f3(r.startup.median) << " | " << f4(r.interframe.median) << " | "
           << f4(r.t_io.median) << " | " << f4(r.t_or.median) << " | " << f3(r.pred_overall.median) << " | "
           << pct(r.pred_error()) << " | " << f3(r.paper_overall.median) << " | " << pct(r.paper_error()) << " |\n";
    }
    md << "\nLargest |error| of the tvvr prediction: **" << pct(worst).substr(1) << "** (target: 10%).\n\n";

    md << "## -L auto against the best fixed L\n\n";
    md << "-L auto renders its calibration as the run's first frames (no cache here: every repeat is a first run), so "
          "its overall time counts everything.\n\n";
    md << "| P | chosen L | overall, everything counted (s) | calibration (s) | best fixed L | its overall (s) | ratio | "
          "L = 1 (s) | best vs L = 1 |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
    for (const auto& r : pin.measured) {
        if (!r.key.automatic) continue;
        const sweep_summary* best = best_fixed(pin.measured, r.key);
        const sweep_summary* one = nullptr;
        for (const auto& x : pin.measured)
            if (!x.key.automatic && x.key.P == r.key.P && x.key.L == 1) one = &x;
        if (!best || !one) continue;
        md << "| " << r.key.P << " | " << r.key.L << " | " << f3(r.overall_with_calibration.median) << " | "
           << f3(r.calibration.median) << " | " << best->key.L << " | " << f3(best->overall.median) << " | "
           << pct(r.overall_with_calibration.median / best->overall.median - 1) << " | " << f3(one->overall.median)
           << " | " << pct(best->overall.median / one->overall.median - 1) << " |\n";
    }
    md << "\n(The chosen L can differ between repeats; the row is the L chosen most recently, the times are medians over "
          "all auto runs.)\n\n";

    md << "## Variants at P = 2\n\n| K | distribution | bandwidth (MB/s) | L | overall (s) | predicted tvvr | error | "
          "predicted paper | error |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
    for (const auto& r : rows) {
        if (r.key.automatic || r.key.P != 2) continue;
        md << "| " << r.key.K << " | " << r.key.distribution << " | " << f3(r.key.bandwidth_mbps) << " | " << r.key.L << " | "
           << f3(r.overall.median) << " [" << f3(r.overall.min) << " - " << f3(r.overall.max) << "] | "
           << f3(r.pred_overall.median) << " | " << pct(r.pred_error()) << " | " << f3(r.paper_overall.median) << " | "
           << pct(r.paper_error()) << " |\n";
    }

    md << "\n## Per-node time per frame by stage (Table 1)\n\nMeasured in the runs (busy seconds of a node / frames its "
          "group rendered, median over repeats), in ms:\n\n| P | L | nodes per group | receive | init | ray cast | "
          "composite | deliver |\n| --- | --- | --- | --- | --- | --- | --- | --- |\n";
    for (const auto& r : pin.measured)
        if (!r.key.automatic)
            md << "| " << r.key.P << " | " << r.key.L << " | " << r.group_size << " | " << f3(r.receive.median * 1e3) << " | "
               << f3(r.init.median * 1e3) << " | " << f3(r.raycast.median * 1e3) << " | " << f3(r.composite.median * 1e3)
               << " | " << f3(r.deliver.median * 1e3) << " |\n";
    md << "\nOn one core, brick after brick (thread CPU time; the slowest brick of the group, compositing's work divided "
          "by p), the basis of the calibration beyond the machine, in ms:\n\n| nodes | init | ray cast | composite | "
          "total | extrapolated t_or (s) |\n| --- | --- | --- | --- | --- | --- |\n";
    for (const auto& sc : serial)
        md << "| " << sc.p << " | " << f3(sc.init_s * 1e3) << " | " << f3(sc.raycast_s * 1e3) << " | "
           << f3(sc.composite_s * 1e3) << " | " << f3(sc.total() * 1e3) << " | " << f4(extrapolated.at(sc.p).t_or) << " |\n";
    md << "\nt_io = " << f4(m_io) << " s for every group size (bricks: the host cuts the volume once whatever p), "
       << "t_or(p) = t_io + the total above + " << f4(overhead)
       << " s (what the measured t_g(1) adds to the one-core rendering: receive, deliver, messages).\n\n";

    md << "## Simulated beyond the machine (N = P, K = 0)\n\nFrom `calibration_extrapolated.csv` (each node its own core): "
          "overall time (s) by L, and the best L.\n\n| P | tvvr pipeline, L: overall | best (tvvr) | best (paper) |\n"
          "| --- | --- | --- | --- |\n"
       << sim_table.str() << "\n";

    md << "## Figures\n\n";
    for (const auto& p : pngs) md << "![" << p << "](" << p << ")\n\n";
    md << "## Files\n\n`sweep.csv` (one row per run), `sweep.median.csv` (medians and spreads), `calibration_P*.csv` "
          "(the first repeat's calibration of each sweep), `calibration_extrapolated.csv`, `simulated.csv`, the `.dat` and "
          "`.gp` files of the figures. Schemas: docs/benchmarks.md. This report took "
       << f3(now_s() - t_begin) << " s.\n";
    std::ofstream(out / "report.md") << md.str();
    std::printf("paper: %s written (%.0f s)\n", (out / "report.md").c_str(), now_s() - t_begin);
}

}  // namespace

void add_paper_bench(CLI::App& app, int& status) {
    auto opt = std::make_shared<paper_options>();
    auto* sub = app.add_subcommand("paper", "redo the paper's figures on this machine: sweeps, simulation, plots, report.md");
    sub->add_option("--out", opt->out, "directory for the report, CSVs, plots and the series")->required();
    sub->add_option("--size", opt->size, "volume edge of the synthetic series")->check(CLI::Range(16, 512))->capture_default_str();
    sub->add_option("--steps", opt->steps, "time steps of the series")->check(CLI::Range(2, 4096))->capture_default_str();
    sub->add_option("--image", opt->image, "frame size WxH")->capture_default_str();
    sub->add_option("--repeat", opt->repeat, "repeats per configuration")->check(CLI::Range(1, 100))->capture_default_str();
    sub->add_option("--max-processors", opt->max_P, "largest measured P (1, 2, 4, ...)")->check(CLI::Range(1, 64))->capture_default_str();
    sub->add_option("--io-bandwidth", opt->bandwidth, "MB/s for the sweeps (default: chosen from measured costs)");
    sub->add_flag("!--no-variants", opt->variants, "skip the read-ahead, slices and unlimited-I/O variants");
    sub->callback([opt, &status] {
        run(*opt);
        status = 0;
    });
}

}  // namespace tvvr::bench
