// tvvr-bench regroup: what a change of L costs. The same frames at the same sequence of L
// (switching between two L every --every frames) rendered three ways: at one fixed L (no
// change), inside one pipeline that regroups between frames (how -L auto runs now), and as one
// pipeline run per stretch (how -L auto ran before: each boundary drains, restarts, and its
// first step is cold). The cost of a boundary is (time - fixed time) / boundaries.
#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "bench_common.hpp"
#include "common/error.hpp"
#include "pipeline/animator.hpp"
#include "volume/series.hpp"

namespace tvvr::bench {
namespace {

double load_average() {
    double l = 0;
    if (FILE* f = std::fopen("/proc/loadavg", "r")) {
        if (std::fscanf(f, "%lf", &l) != 1) l = 0;
        std::fclose(f);
    }
    return l;
}

struct regroup_cli {
    std::vector<std::string> inputs;
    int P = 2, a = 1, b = 2, every = 8, steps = 0, repeat = 3, K = 0;
    double bandwidth = 0;
    std::string image = "256x256";
};

void run(const regroup_cli& c) {
    const series s = open_series(c.inputs);
    pipeline::options o;
    o.flow.processors = c.P;
    o.flow.partitions = c.a;
    o.io.readahead = c.K;
    o.output.write_frames = false;
    o.io.bandwidth_mbps = c.bandwidth;
    if (std::sscanf(c.image.c_str(), "%dx%d", &o.view.camera.width, &o.view.camera.height) != 2) throw error("--image " + c.image + ": expected WxH");
    const int N = c.steps > 0 ? std::min(c.steps, s.size()) : s.size();
    for (int i = 0; i < N; ++i) o.only_frames.push_back(i);
    auto L_of = [&](int f) { return (f / c.every) % 2 == 0 ? c.a : c.b; };
    const int boundaries = (N - 1) / c.every;

    auto fixed = [&](int L) {
        pipeline::options r = o;
        r.flow.partitions = L;
        const double t0 = now_s();
        (void)pipeline::animate(s, r);
        return now_s() - t0;
    };
    auto regrouping = [&] {
        pipeline::options r = o;
        r.flow.regroup_to = {c.b};
        const pipeline::regroup_fn g = [&](int f, int, const std::vector<metrics::frame_record>&) { return L_of(f); };
        const double t0 = now_s();
        (void)pipeline::animate(pipeline::make_plan(s, r), {}, {}, g);
        return now_s() - t0;
    };
    auto restarting = [&] {
        const double t0 = now_s();
        for (int f = 0; f < N; f += c.every) {
            pipeline::options r = o;
            r.flow.partitions = L_of(f);
            r.only_frames.assign(o.only_frames.begin() + f, o.only_frames.begin() + std::min(N, f + c.every));
            (void)pipeline::animate(s, r);
        }
        return now_s() - t0;
    };
    std::vector<double> ta, tb, tg, tr;
    std::printf("config,repeat,wall_s,load1\n");
    for (int rep = 0; rep < c.repeat; ++rep) {
        // Rotated, so that a drift in the machine's load does not always land on one of them.
        for (int i = 0; i < 4; ++i) {
            const int which = (i + rep) % 4;
            double t = 0;
            const char* name = "";
            switch (which) {
                case 0: ta.push_back(t = fixed(c.a)); name = "fixed_a"; break;
                case 1: tb.push_back(t = fixed(c.b)); name = "fixed_b"; break;
                case 2: tg.push_back(t = regrouping()); name = "regroup"; break;
                default: tr.push_back(t = restarting()); name = "restart"; break;
            }
            std::printf("%s,%d,%.4f,%.2f\n", name, rep, t, load_average());
            std::fflush(stdout);
        }
    }
    const double ma = summarize(ta).median, mb = summarize(tb).median, mg = summarize(tg).median,
                 mr = summarize(tr).median;
    // What a switching run would take without any cost per boundary: each stretch at its L's rate.
    int na = 0;
    for (int f = 0; f < N; ++f) na += L_of(f) == c.a;
    const double ideal = ma * na / N + mb * (N - na) / N;
    std::printf("# P = %d, %d frames, L %d <-> %d every %d frames (%d boundaries), K = %d, %.1f MB/s, medians of %d\n", c.P,
                N, c.a, c.b, c.every, boundaries, c.K, c.bandwidth, c.repeat);
    std::printf("# fixed L = %d: %.3f s; fixed L = %d: %.3f s; mix of the two without a boundary cost: %.3f s\n", c.a, ma,
                c.b, mb, ideal);
    std::printf("# regrouping in one pipeline: %.3f s, %+.4f s per boundary\n", mg, boundaries ? (mg - ideal) / boundaries : 0.0);
    std::printf("# one pipeline per stretch:   %.3f s, %+.4f s per boundary\n", mr, boundaries ? (mr - ideal) / boundaries : 0.0);
}

}  // namespace

void add_regroup_bench(CLI::App& app, int& status) {
    auto opt = std::make_shared<regroup_cli>();
    auto* sub = app.add_subcommand("regroup", "what a change of L costs: regrouping inside one pipeline against a restart per stretch");
    sub->add_option("INPUT", opt->inputs, "a directory, glob or files of one series")->required();
    sub->add_option("-P,--processors", opt->P, "rendering nodes")->check(CLI::Range(1, 512))->capture_default_str();
    sub->add_option("--from", opt->a, "the first L")->capture_default_str();
    sub->add_option("--to", opt->b, "the other L")->capture_default_str();
    sub->add_option("--every", opt->every, "frames between two changes")->check(CLI::Range(1, 100000))->capture_default_str();
    sub->add_option("--steps", opt->steps, "render the first N steps (0: all)")->capture_default_str();
    sub->add_option("--repeat", opt->repeat, "repeats of each way")->check(CLI::Range(1, 100))->capture_default_str();
    sub->add_option("--readahead", opt->K, "K")->check(CLI::Range(0, 64))->capture_default_str();
    sub->add_option("--io-bandwidth", opt->bandwidth, "limit reads to MB/s, 0 = unlimited")->capture_default_str();
    sub->add_option("--image", opt->image, "frame size WxH")->capture_default_str();
    sub->callback([opt, &status] {
        run(*opt);
        status = 0;
    });
}

}  // namespace tvvr::bench
