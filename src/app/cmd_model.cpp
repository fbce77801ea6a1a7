// tvvr model: predict (closed form) or simulate (discrete events) T(L), start-up and
// inter-frame delay for every valid L by tvvr's pipeline model or the paper's, choose L per
// criterion, and calibrate from runs.
#include <cstdio>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "app/choice.hpp"
#include "app/cli.hpp"
#include "common/error.hpp"
#include "common/stream_text.hpp"
#include "metrics/csv.hpp"
#include "model/choose.hpp"
#include "model/simulate.hpp"

namespace tvvr::app {

namespace {

struct model_args {
    std::string calibration;
    int P = 0;
    int N = 0;
    int K = 0;
    int frames = 0;  // --frames: frames over the N steps (0: one per step)
    std::string interpolation = "linear";
    std::optional<std::string> criterion;
    std::string csv;
    std::string model = "tvvr";
    std::string distribution = "bricks";
};

// The steps a group's inbox holds (model::simulate_queued's queue), as pipeline::group_queue
// gives it for the distribution mode: the model CLI does not link the pipeline.
int queue_of(const std::string& distribution) {
    if (distribution == "slices") return 0;
    if (distribution == "bricks" || distribution == "direct") return 1;
    throw error("--distribution " + distribution + ": expected slices, bricks or direct");
}

void add_common(CLI::App* sub, model_args& a) {
    sub->add_option("--calibration", a.calibration, "CSV group_size,t_io,t_or[,t_read] in seconds")
        ->required();
    sub->add_option("-P,--processors", a.P, "rendering nodes")->required()->check(CLI::PositiveNumber);
    sub->add_option("-N,--steps", a.N, "time steps read (one frame each unless --frames)")->required()->check(CLI::PositiveNumber);
    sub->add_option("--frames", a.frames, "frames rendered, spread evenly over the N steps' time (render --frames)")
        ->check(CLI::PositiveNumber);
    sub->add_option("--time-interpolation", a.interpolation, "linear or nearest: the steps a frame between two reads")
        ->capture_default_str();
    sub->add_option("-K,--readahead", a.K, "read-ahead buffers (0: the paper's machine)")
        ->check(CLI::NonNegativeNumber);
    sub->add_option("--criterion", a.criterion, "overall, startup or interframe: print only that choice");
    sub->add_option("--csv", a.csv, "write L,group_size,overall_s,startup_s,interframe_s");
    sub->add_option("--model", a.model, "tvvr (its own pipeline: the next step waits in the group's inbox) or paper (4.1-4.3)")
        ->capture_default_str();
    sub->add_option("--distribution", a.distribution, "slices, bricks or direct: what a group's inbox holds (--model tvvr)")
        ->capture_default_str();
}

model::sweep sweep_for(const model_args& a, bool simulated) {
    const auto cal = model::read_calibration_csv(a.calibration);
    if (a.interpolation != "linear" && a.interpolation != "nearest")
        throw usage_error("--time-interpolation " + a.interpolation + ": expected linear or nearest");
    const model::model_kind kind = parse_choice(model::model_kind_names, a.model, "--model");
    if (a.frames == 0) return model::sweep_of(kind, simulated, cal, a.P, a.N, a.K, queue_of(a.distribution));
    // The frames' reads are a list, one entry a frame: bounded before it is made.
    constexpr int most_frames = 100'000'000;
    if (a.frames > most_frames)
        throw usage_error("--frames " + std::to_string(a.frames) + ": the model simulates every frame; at most " +
                          std::to_string(most_frames));
    const std::vector<int> reads = model::timeline_reads(a.N, a.frames, a.interpolation == "linear");
    return model::sweep_of(kind, simulated, cal, a.P, reads, a.K, queue_of(a.distribution));
}

void report(const model_args& a, bool simulated) {
    std::optional<model::criterion> only;
    if (a.criterion) only = parse_choice(model::criterion_names, *a.criterion, "--criterion");
    const model::model_kind kind = parse_choice(model::model_kind_names, a.model, "--model");
    const auto s = sweep_for(a, simulated);

    std::printf("%s by the %s model: P = %d, N = %d, K = %d, calibration %s\n", simulated ? "simulated" : "predicted",
                kind == model::model_kind::tvvr ? "tvvr pipeline's (simulate_queued)" : "paper's", a.P, a.N, a.K,
                a.calibration.c_str());
    if (a.frames > 0)
        std::printf("%d frames over the %d steps (%s): each step read once, every frame rendered (simulated)\n", a.frames, a.N,
                    a.interpolation.c_str());
    if (kind == model::model_kind::paper && !simulated && a.K > 0)
        std::printf("(K >= 1: closed form with unbounded buffers, a lower bound; 'simulate' is exact)\n");
    std::printf("%6s %6s %12s %12s %14s\n", "L", "P/L", "overall_s", "startup_s", "interframe_s");
    for (const auto& r : s.rows)
        std::printf("%6d %6d %12.4f %12.4f %14.4f\n", r.L, r.group_size, r.overall_s, r.startup_s,
                    r.interframe_s);
    if (!s.skipped.empty()) {
        std::string list;
        for (int L : s.skipped) list += (list.empty() ? "" : ", ") + std::to_string(L);
        std::printf("skipped L = %s: group size not in the calibration\n", list.c_str());
    }
    const auto& base = s.rows.front();  // smallest calibrated L, usually L = 1
    for (model::criterion c : {model::criterion::overall, model::criterion::startup,
                               model::criterion::interframe}) {
        if (only && *only != c) continue;
        const auto& best = model::choose(s.rows, c);
        const double v = c == model::criterion::overall ? best.overall_s
                         : c == model::criterion::startup ? best.startup_s
                                                           : best.interframe_s;
        const auto pct = base.overall_s > 0 ? 100.0 * (1.0 - best.overall_s / base.overall_s) : 0.0;
        const std::string name(model::criterion_name(c));
        std::string value;
        if (c != model::criterion::overall) {
            char buf[64];
            std::snprintf(buf, sizeof buf, "%s %.4f s; ", name.c_str(), v);
            value = buf;
        }
        std::printf("best L for %-10s: %4d  (%soverall %.4f s, %.1f%% below L = %d)\n", name.c_str(),
                    best.L, value.c_str(), best.overall_s, pct, base.L);
    }
    if (!a.csv.empty()) {
        std::ostringstream out;
        out << "L,group_size,overall_s,startup_s,interframe_s\n";
        for (const auto& r : s.rows)
            out << r.L << ',' << r.group_size << ',' << metrics::csv::format(r.overall_s) << ','
                << metrics::csv::format(r.startup_s) << ',' << metrics::csv::format(r.interframe_s)
                << '\n';
        metrics::csv::write_atomically(a.csv, text_of(out));
    }
}

// "P:FILE" -> (P, the frames CSV's log).
std::pair<int, metrics::run_log> calibration_run(const std::string& spec) {
    const auto colon = spec.find(':');
    int p = 0;
    if (colon != std::string::npos) {
        try {
            std::size_t used = 0;
            p = std::stoi(spec.substr(0, colon), &used);
            if (used != colon) p = 0;
        } catch (const std::exception&) {
            p = 0;
        }
    }
    if (p < 1) throw error("--run '" + spec + "': expected GROUP_SIZE:FRAMES.csv, e.g. 4:m4.csv");
    return {p, metrics::read_frames_csv(spec.substr(colon + 1))};
}

}  // namespace

void add_model_command(CLI::App& app, context& ctx) {
    auto* sub = app.add_subcommand("model", "predict, simulate and choose the partitioning L");
    sub->require_subcommand(1);
    // CLI11 keeps references to the options; the arguments live as long as the application.
    auto args = std::make_shared<model_args>();
    auto* predict = sub->add_subcommand("predict", "closed-form T(L), start-up and inter-frame for every valid L");
    add_common(predict, *args);
    predict->callback([args, &ctx] {
        report(*args, false);
        ctx.status = 0;
    });
    auto* simulate = sub->add_subcommand("simulate", "the same by discrete-event simulation, any P");
    add_common(simulate, *args);
    simulate->callback([args, &ctx] {
        report(*args, true);
        ctx.status = 0;
    });

    auto* choose = sub->add_subcommand("choose", "the best L for a criterion, one line");
    add_common(choose, *args);
    choose->callback([args, &ctx] {
        const auto s = sweep_for(*args, true);
        const model::criterion c = parse_choice(model::criterion_names, args->criterion.value_or("overall"), "--criterion");
        const auto& best = model::choose(s.rows, c);
        std::printf("L = %d (groups of %d) by the %s model for %s: overall %.4f s, start-up %.4f s, %.4f s between frames\n",
                    best.L, best.group_size, args->model.c_str(), std::string(model::criterion_name(c)).c_str(),
                    best.overall_s, best.startup_s, best.interframe_s);
        ctx.status = 0;
    });

    auto runs = std::make_shared<std::vector<std::string>>();
    auto out = std::make_shared<std::string>();
    auto* calibrate = sub->add_subcommand(
        "calibrate", "t_io, t_or, t_read per group size from --metrics CSVs of K = 0 runs");
    calibrate->add_option("--run", *runs, "GROUP_SIZE:FRAMES.csv (repeat; one-partition runs: GROUP_SIZE = P)")
        ->required();
    calibrate->add_option("-o,--output", *out, "calibration CSV to write")->required();
    calibrate->callback([runs, out, &ctx] {
        std::vector<std::pair<int, metrics::run_log>> logs;
        for (const auto& r : *runs) logs.push_back(calibration_run(r));
        const auto cal = model::calibrate(logs);
        model::write_calibration_csv(*out, cal);
        for (const auto& [p, c] : cal.entries())
            std::printf("group size %4d: t_io %.4f s, t_or %.4f s, t_read %.4f s\n", p, c.t_io, c.t_or,
                        c.t_read);
        std::printf("wrote %s\n", out->c_str());
        ctx.status = 0;
    });
}

}  // namespace tvvr::app
