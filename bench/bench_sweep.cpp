// tvvr-bench sweep: every partitioning L of P nodes, measured R times in-process through
// pipeline::animate, each repeat next to the model's prediction from a calibration made in it.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "bench_common.hpp"
#include "common/divisors.hpp"
#include "common/error.hpp"
#include "metrics/csv.hpp"
#include "model/choose.hpp"
#include "pipeline/animator.hpp"
#include "pipeline/auto_partition.hpp"
#include "pipeline/auto_run.hpp"
#include "volume/series.hpp"

namespace tvvr::bench {
namespace {

pipeline::distribution parse_distribution(const std::string& d) {
    if (d == "slices") return pipeline::distribution::slices;
    if (d == "bricks") return pipeline::distribution::bricks;
    if (d == "direct") return pipeline::distribution::direct;
    throw error("--distribution " + d + ": expected slices, bricks or direct");
}

pipeline::sync_mode parse_sync(const std::string& s) {
    if (s == "dataflow") return pipeline::sync_mode::dataflow;
    if (s == "lockstep") return pipeline::sync_mode::lockstep;
    throw error("--sync " + s + ": expected dataflow or lockstep");
}

void parse_image(const std::string& s, tvvr::camera_params& cam) {
    int w = 0, h = 0;
    char tail;
    if (std::sscanf(s.c_str(), "%dx%d%c", &w, &h, &tail) != 2 || w < 1 || h < 1 || w > 16384 || h > 16384)
        throw error("--image " + s + ": expected WxH");
    cam.width = w;
    cam.height = h;
}

// Per frame on one node, mean over the nodes that rendered anything: what Table 1 tabulates.
void stage_means(const metrics::run_log& log, int L, sweep_run& r) {
    std::vector<int> frames_of(static_cast<std::size_t>(L), 0);
    for (const auto& f : log.frames) ++frames_of[static_cast<std::size_t>(f.group)];
    std::array<double, metrics::stage_count> sum{};
    int nodes = 0;
    for (const auto& n : log.nodes) {
        const int fr = frames_of[static_cast<std::size_t>(n.group)];
        if (fr == 0) continue;
        ++nodes;
        for (std::size_t i = 0; i < metrics::stage_count; ++i) sum[i] += n.busy[i] / fr;
    }
    auto mean = [&](metrics::stage s) { return nodes ? sum[static_cast<std::size_t>(s)] / nodes : NAN; };
    r.receive_s = mean(metrics::stage::receive);
    r.init_s = mean(metrics::stage::init);
    r.raycast_s = mean(metrics::stage::raycast);
    r.composite_s = mean(metrics::stage::composite);
    r.deliver_s = mean(metrics::stage::deliver);
}

const model::prediction* row_of(const model::sweep& s, int L) {
    for (const auto& r : s.rows)
        if (r.L == L) return &r;
    return nullptr;
}

}  // namespace

std::vector<sweep_run> run_sweep(const sweep_config& cfg, csv_writer* csv) {
    const series s = open_series(cfg.inputs);
    const int total = cfg.steps > 0 ? std::min(cfg.steps, s.size()) : s.size();
    std::vector<int> steps;
    for (int i = 0; i < total; ++i) steps.push_back(i);
    std::vector<int> Ls = cfg.partitions.empty() ? divisors(cfg.P) : cfg.partitions;
    for (int L : Ls)
        if (L < 1 || cfg.P % L != 0) throw error("--partitions: " + std::to_string(L) + " does not divide P = " + std::to_string(cfg.P));
    std::string label;
    for (const auto& in : cfg.inputs) label += (label.empty() ? "" : " ") + in;

    std::vector<sweep_run> out;
    for (int K : cfg.readahead)
        for (const auto& dist_name : cfg.distributions)
            for (const auto& sync_name : cfg.syncs) {
                pipeline::options o;
                o.flow.processors = cfg.P;
                o.io.readahead = K;
                o.io.bandwidth_mbps = cfg.bandwidth_mbps;
                o.flow.dist = parse_distribution(dist_name);
                o.flow.sync = parse_sync(sync_name);
                parse_image(cfg.image, o.view.camera);
                o.only_frames = steps;  // one frame per step: frame numbers are step numbers
                o.output.write_frames = !cfg.out_dir.empty();
                o.output.out_dir = cfg.out_dir;
                o.output.format = pipeline::frame_format::exr;

                // Warm-up, not counted: page cache, first-touch of the allocator's arenas.
                {
                    pipeline::options w = o;
                    w.flow.partitions = cfg.P;
                    w.only_frames = {steps.begin(), steps.begin() + std::min<std::ptrdiff_t>(cfg.P * 2, total)};
                    w.output.write_frames = false;
                    (void)pipeline::animate(s, w);
                }
                for (int rep = 0; rep < cfg.repeat; ++rep) {
                    const pipeline::partition_choice choice =
                        pipeline::choose_partitions(s, o, model::criterion::overall, cfg.calibration_steps);
                    if (rep == 0 && !cfg.calibration_csv.empty()) {
                        std::string path = cfg.calibration_csv;
                        if (cfg.readahead.size() * cfg.distributions.size() * cfg.syncs.size() > 1)
                            path += "." + std::to_string(K) + "-" + dist_name + "-" + sync_name + ".csv";
                        model::write_calibration_csv(path, choice.cal);
                    }
                    const model::sweep paper = model::predict(choice.cal, cfg.P, total, K);

                    auto measure = [&](int L, bool automatic) {
                        pipeline::options run = o;
                        run.flow.partitions = automatic ? 0 : L;
                        pipeline::result res;
                        if (automatic) {
                            // -L auto as tvvr render runs it: its calibration is the run's first
                            // frames, so it is inside overall_s; no cache, so every repeat pays it.
                            run.flow.regroup.calibration_steps = cfg.calibration_steps;
                            res = pipeline::animate(pipeline::make_plan(s, run));
                            L = res.regroup->initial_L;
                        } else {
                            res = pipeline::animate(s, run);
                        }
                        const metrics::derived d = metrics::derive(res.log);
                        sweep_run r;
                        r.key = {cfg.P, L, K, dist_name, sync_name, cfg.bandwidth_mbps, automatic};
                        r.repeat = rep;
                        r.group_size = cfg.P / L;
                        r.frames = d.frames;
                        char img[32];
                        std::snprintf(img, sizeof img, "%dx%d", o.view.camera.width, o.view.camera.height);
                        r.image = img;
                        r.io = io::backend_name(res.backend);
                        r.dataset = label;
                        r.pinned = res.pinned;
                        r.startup_s = d.startup_latency_s;
                        r.overall_s = d.overall_s;
                        r.interframe_s = d.interframe_s;
                        r.gap_max_s = d.gap_max_s;
                        r.gap_spread_s = d.gap_spread_s;
                        r.t_io_s = d.t_io_mean_s;
                        r.t_or_s = d.t_or_mean_s;
                        r.node_utilisation = d.node_utilisation;
                        r.io_utilisation = d.io_utilisation;
                        stage_means(res.log, L, r);
                        r.setup_s = choice.setup_s;
                        r.calibration_s = automatic ? 0.0 : choice.calibration_s;  // auto: inside overall_s
                        if (const auto* p = row_of(choice.predicted, L)) {
                            r.pred_overall_s = p->overall_s + choice.setup_s;
                            r.pred_startup_s = p->startup_s + choice.setup_s;
                            r.pred_interframe_s = p->interframe_s;
                        }
                        if (const auto* p = row_of(paper, L)) {
                            r.paper_overall_s = p->overall_s + choice.setup_s;
                            r.paper_startup_s = p->startup_s + choice.setup_s;
                        }
                        const model::step_cost& c = choice.cal.at(cfg.P / L);
                        r.cal_t_io = c.t_io;
                        r.cal_t_or = c.t_or;
                        r.cal_t_read = c.t_read;
                        if (csv) csv->row(sweep_run_fields(r));
                        if (!cfg.quiet)
                            std::fprintf(stderr,
                                         "  P=%d L=%-2d K=%d %s %s rep %d%s: overall %.3f s (predicted %.3f, paper %.3f), "
                                         "start-up %.3f s, t_io %.4f t_or %.4f\n",
                                         cfg.P, L, K, dist_name.c_str(), sync_name.c_str(), rep, automatic ? " auto" : "",
                                         r.overall_s, r.pred_overall_s, r.paper_overall_s, r.startup_s, r.t_io_s, r.t_or_s);
                        out.push_back(r);
                    };
                    if (cfg.automatic) measure(choice.L, true);
                    // Rotate the order of L from repeat to repeat, so a drift in the machine's load
                    // does not always land on the same L.
                    for (std::size_t i = 0; i < Ls.size(); ++i) measure(Ls[(i + static_cast<std::size_t>(rep)) % Ls.size()], false);
                }
            }
    return out;
}

namespace {

struct sweep_cli {
    sweep_config cfg;
    std::string input;
    std::string partitions = "all";
    std::vector<int> readahead{0};
    std::string csv, summary_csv;
};

std::vector<int> parse_list(const std::string& text, const char* option) {
    std::vector<int> out;
    std::size_t at = 0;
    while (at <= text.size()) {
        const std::size_t comma = std::min(text.find(',', at), text.size());
        const std::string item = text.substr(at, comma - at);
        try {
            std::size_t used = 0;
            out.push_back(std::stoi(item, &used));
            if (used != item.size()) throw std::invalid_argument(item);
        } catch (const std::exception&) {
            throw error(std::string(option) + " " + text + ": expected integers separated by commas");
        }
        at = comma + 1;
    }
    return out;
}

}  // namespace

void add_sweep_bench(CLI::App& app, int& status) {
    auto opt = std::make_shared<sweep_cli>();
    auto* sub = app.add_subcommand("sweep", "overall, start-up and inter-frame time of every L, measured and predicted");
    sub->add_option("INPUT", opt->cfg.inputs, "a directory, glob or files of one series")->required();
    sub->add_option("-P,--processors", opt->cfg.P, "rendering nodes")->check(CLI::Range(1, 512));
    sub->add_option("--partitions", opt->partitions, "all, or a list of L (1,2,4)")->capture_default_str();
    sub->add_option("--repeat", opt->cfg.repeat, "repeats of each L (each after its own calibration)")
        ->check(CLI::Range(1, 100))
        ->capture_default_str();
    sub->add_option("--readahead", opt->readahead, "K, or a list K,K,..")->delimiter(',');
    sub->add_option("--distribution", opt->cfg.distributions, "slices, bricks, direct (a list: each a variant)")->delimiter(',');
    sub->add_option("--sync", opt->cfg.syncs, "dataflow, lockstep (a list: each a variant)")->delimiter(',');
    sub->add_option("--io-bandwidth", opt->cfg.bandwidth_mbps, "limit reads to MB/s, 0 = unlimited")->capture_default_str();
    sub->add_option("--steps", opt->cfg.steps, "render the first N steps (0: all)")->capture_default_str();
    sub->add_option("--image", opt->cfg.image, "frame size WxH")->capture_default_str();
    sub->add_option("--calibration-steps", opt->cfg.calibration_steps, "steps per group in the calibration run of each L")
        ->check(CLI::Range(1, 64))
        ->capture_default_str();
    sub->add_flag("!--no-auto", opt->cfg.automatic, "do not also run -L auto");
    sub->add_option("-o,--output", opt->cfg.out_dir, "write the frames (EXR) there; default: no output");
    sub->add_option("--csv", opt->csv, "CSV of runs, one row per run (appended)")->required();
    sub->add_option("--summary-csv", opt->summary_csv, "CSV of medians and spreads per L (default: CSV stem + .median.csv)");
    sub->add_option("--calibration", opt->cfg.calibration_csv, "write the first repeat's calibration CSV there");
    sub->add_flag("-q,--quiet", opt->cfg.quiet, "no line per run");
    sub->callback([opt, &status] {
        sweep_cli& c = *opt;
        c.cfg.readahead = c.readahead;
        if (c.partitions != "all") c.cfg.partitions = parse_list(c.partitions, "--partitions");
        std::vector<sweep_run> runs;
        {
            csv_writer w(c.csv, sweep_run_header());
            runs = run_sweep(c.cfg, &w);
        }
        std::string summary = c.summary_csv;
        if (summary.empty()) {
            summary = c.csv;
            if (summary.size() > 4 && summary.substr(summary.size() - 4) == ".csv") summary.resize(summary.size() - 4);
            summary += ".median.csv";
        }
        // Medians over everything the run CSV holds now, earlier sweeps appended to it included.
        const auto rows = summarize_sweep(read_sweep_runs(c.csv));
        std::remove(summary.c_str());
        csv_writer w(summary, sweep_summary_header());
        std::printf("%4s %3s %4s %2s %-6s %10s %10s %10s %9s %9s %9s\n", "P", "L", "auto", "K", "dist", "overall", "spread",
                    "predicted", "error", "paper", "start-up");
        for (const auto& r : rows) {
            w.row(sweep_summary_fields(r));
            std::printf("%4d %3d %4s %2d %-6s %10.3f %10.3f %10.3f %8.1f%% %9.3f %9.3f\n", r.key.P, r.key.L,
                        r.key.automatic ? "yes" : "", r.key.K, r.key.distribution.c_str(), r.overall.median,
                        r.overall.spread(), r.pred_overall.median, 100 * r.pred_error(), r.paper_overall.median,
                        r.startup.median);
        }
        status = 0;
    });
}

void add_plot_bench(CLI::App& app, int& status) {
    struct plot_cli {
        std::string csv, out, about;
        int P = 2;
    };
    auto opt = std::make_shared<plot_cli>();
    auto* sub = app.add_subcommand("plot", "the figures (PNG, gnuplot) from the run CSV of tvvr-bench sweep");
    sub->add_option("--csv", opt->csv, "run CSV written by tvvr-bench sweep")->required();
    sub->add_option("--out", opt->out, "directory for the .dat, .gp and .png files")->required();
    sub->add_option("--fig6-processors", opt->P, "the P of Figs. 6 and 7")->capture_default_str();
    sub->add_option("--about", opt->about, "second title line: data size, I/O limit, machine (default: from the CSV)");
    sub->callback([opt, &status] {
        plot_inputs in;
        const auto runs = read_sweep_runs(opt->csv);
        in.measured = summarize_sweep(runs);
        in.fig6_P = opt->P;
        in.about = opt->about;
        if (in.about.empty() && !runs.empty()) {
            // What the CSV knows: the dataset, image, I/O limit; the machine is this one's.
            const machine_info mi = this_machine();
            const auto& r = runs.front();
            // The data size, read off the series when it is still there (the CSV names its path).
            std::string data = r.dataset;
            try {
                const series s = open_series({r.dataset});
                data = std::to_string(s.dims.x) + "x" + std::to_string(s.dims.y) + "x" + std::to_string(s.dims.z) + " " +
                       std::string(scalar_name(s.type)) + " (" + std::filesystem::path(r.dataset).filename().string() + ")";
            } catch (const tvvr::error&) {
            }
            char about[512];
            std::snprintf(about, sizeof about, "%s, %zu frames, image %s, --io-bandwidth %g MB/s; %d-core %s", data.c_str(),
                          static_cast<std::size_t>(r.frames), r.image.c_str(), r.key.bandwidth_mbps, mi.cores, mi.cpu.c_str());
            in.about = about;
        }
        for (const auto& png : write_plots(opt->out, in)) std::printf("%s/%s\n", opt->out.c_str(), png.c_str());
        status = 0;
    });
}

}  // namespace tvvr::bench
