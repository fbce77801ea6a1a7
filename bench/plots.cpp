// The paper's figures from sweep summaries: gnuplot data files and scripts, rendered to PNG.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>

#include "bench_common.hpp"
#include "common/error.hpp"

namespace tvvr::bench {
namespace {

namespace fs = std::filesystem;

void write_file(const fs::path& p, const std::string& text) {
    std::ofstream f(p);
    if (!f) throw error(p.string() + ": cannot write");
    f << text;
}

std::string g(double v) {
    if (std::isnan(v)) return "NaN";
    char b[32];
    std::snprintf(b, sizeof b, "%.6g", v);
    return b;
}

// The rows a figure shows: the fixed partitionings of the first variant (K, distribution,
// sync, bandwidth) of each P.
std::vector<const sweep_summary*> fixed_of(const std::vector<sweep_summary>& rows, int P) {
    std::vector<const sweep_summary*> out;
    for (const auto& r : rows) {
        if (r.key.automatic || r.key.P != P) continue;
        if (!out.empty()) {
            const auto& k = out.front()->key;
            if (r.key.K != k.K || r.key.distribution != k.distribution || r.key.sync != k.sync ||
                r.key.bandwidth_mbps != k.bandwidth_mbps)
                continue;
        }
        out.push_back(&r);
    }
    return out;
}

std::set<int> processors_of(const std::vector<sweep_summary>& rows) {
    std::set<int> ps;
    for (const auto& r : rows) ps.insert(r.key.P);
    return ps;
}

const char* preamble =
    "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) { set terminal pngcairo size 900,600 font 'sans,11' } "
    "else { set terminal png size 900,600 }\n"
    "set datafile missing 'NaN'\nset key outside right top\nset grid\n";

bool run_gnuplot(const fs::path& dir, const std::string& script) {
    const std::string cmd = "cd '" + dir.string() + "' && gnuplot '" + script + "' 2> '" + script + ".log'";
    return std::system(cmd.c_str()) == 0;
}

}  // namespace

std::vector<std::string> write_plots(const std::string& dir_name, const plot_inputs& in) {
    const fs::path dir(dir_name);
    fs::create_directories(dir);
    std::vector<std::string> scripts, pngs;

    // Fig. 5: overall time against L (log2) for several P: measured (median, min-max) and simulated.
    {
        std::string plot;
        for (int P : processors_of(in.measured)) {
            const auto rows = fixed_of(in.measured, P);
            if (rows.empty()) continue;
            std::string dat = "# L overall_median overall_min overall_max predicted\n";
            for (const auto* r : rows)
                dat += std::to_string(r->key.L) + " " + g(r->overall.median) + " " + g(r->overall.min) + " " +
                       g(r->overall.max) + " " + g(r->pred_overall.median) + "\n";
            const std::string f = "fig5_measured_P" + std::to_string(P) + ".dat";
            write_file(dir / f, dat);
            plot += std::string(plot.empty() ? "" : ", ") + "'" + f + "' using 1:2:3:4 with yerrorlines lw 2 title 'P = " +
                    std::to_string(P) + " measured'";
        }
        for (int P : processors_of(in.simulated)) {
            const auto rows = fixed_of(in.simulated, P);
            if (rows.empty()) continue;
            std::string dat = "# L predicted_overall\n";
            for (const auto* r : rows) dat += std::to_string(r->key.L) + " " + g(r->pred_overall.median) + "\n";
            const std::string f = "fig5_simulated_P" + std::to_string(P) + ".dat";
            write_file(dir / f, dat);
            plot += std::string(plot.empty() ? "" : ", ") + "'" + f + "' using 1:2 with linespoints dt 2 title 'P = " +
                    std::to_string(P) + " simulated'";
        }
        if (!plot.empty()) {
            write_file(dir / "fig5.gp", std::string(preamble) + "set output 'fig5_overall_vs_L.png'\n" +
                                            "set logscale x 2\nset logscale y\nset xlabel 'partitions L'\nset ylabel 'overall time (s)'\n"
                                            "set title 'Overall time against L (Fig. 5): measured N = series, simulated N = P'\nplot " + plot + "\n");
            scripts.push_back("fig5.gp");
            pngs.push_back("fig5_overall_vs_L.png");
        }
    }

    // Fig. 6: start-up latency, overall and inter-frame delay against L for one P.
    // Fig. 7: measured against predicted overall time for the same P.
    const auto six = fixed_of(in.measured, in.fig6_P);
    if (!six.empty()) {
        std::string dat =
            "# L overall_med overall_min overall_max startup_med startup_min startup_max interframe_med interframe_min "
            "interframe_max pred_overall pred_startup pred_interframe paper_overall\n";
        for (const auto* r : six)
            dat += std::to_string(r->key.L) + " " + g(r->overall.median) + " " + g(r->overall.min) + " " +
                   g(r->overall.max) + " " + g(r->startup.median) + " " + g(r->startup.min) + " " + g(r->startup.max) +
                   " " + g(r->interframe.median) + " " + g(r->interframe.min) + " " + g(r->interframe.max) + " " +
                   g(r->pred_overall.median) + " " + g(r->pred_startup.median) + " " + g(r->pred_interframe.median) +
                   " " + g(r->paper_overall.median) + "\n";
        write_file(dir / "fig6.dat", dat);
        const std::string P = std::to_string(in.fig6_P);
        write_file(dir / "fig6.gp",
                   std::string(preamble) + "set output 'fig6_criteria_vs_L.png'\nset logscale x 2\n"
                   "set xlabel 'partitions L'\nset ylabel 'time (s)'\nset y2label 'inter-frame delay (s)'\n"
                   "set ytics nomirror\nset y2tics\nset title 'Start-up, overall and inter-frame against L, P = " + P +
                   " (Fig. 6)'\n"
                   "plot 'fig6.dat' using 1:2:3:4 with yerrorlines lw 2 title 'overall', "
                   "'' using 1:5:6:7 with yerrorlines lw 2 title 'start-up latency', "
                   "'' using 1:8:9:10 axes x1y2 with yerrorlines lw 2 title 'inter-frame (right)', "
                   "'' using 1:11 with lines dt 2 lc 1 title 'overall predicted', "
                   "'' using 1:12 with lines dt 2 lc 2 title 'start-up predicted', "
                   "'' using 1:13 axes x1y2 with lines dt 2 lc 3 title 'inter-frame predicted'\n");
        scripts.push_back("fig6.gp");
        pngs.push_back("fig6_criteria_vs_L.png");
        write_file(dir / "fig7.gp",
                   std::string(preamble) + "set output 'fig7_measured_vs_predicted.png'\nset logscale x 2\n"
                   "set xlabel 'partitions L'\nset ylabel 'overall time (s)'\nset yrange [0:*]\n"
                   "set title 'Measured against predicted overall time, P = " + P + " (Fig. 7)'\n"
                   "plot 'fig6.dat' using 1:2:3:4 with yerrorlines lw 2 title 'measured (median, min-max)', "
                   "'' using 1:11 with linespoints lw 2 title 'predicted: tvvr pipeline', "
                   "'' using 1:14 with linespoints dt 2 title 'predicted: paper (4.3)'\n");
        scripts.push_back("fig7.gp");
        pngs.push_back("fig7_measured_vs_predicted.png");
    }

    // Every measured configuration: predicted against measured, with y = x.
    {
        std::string dat = "# measured_overall predicted_overall paper_overall P L\n";
        int n = 0;
        for (const auto& r : in.measured)
            if (!r.key.automatic) {
                dat += g(r.overall.median) + " " + g(r.pred_overall.median) + " " + g(r.paper_overall.median) + " " +
                       std::to_string(r.key.P) + " " + std::to_string(r.key.L) + "\n";
                ++n;
            }
        if (n > 0) {
            write_file(dir / "fig7_scatter.dat", dat);
            write_file(dir / "fig7_scatter.gp",
                       std::string(preamble) + "set output 'fig7_scatter.png'\nset xlabel 'measured overall (s)'\n"
                       "set ylabel 'predicted overall (s)'\nset size ratio -1\nset xrange [0:*]\nset yrange [0:*]\n"
                       "set title 'Every measured configuration against its prediction'\n"
                       "plot x with lines lc rgb 'gray' title 'y = x', 1.1*x with lines dt 3 lc rgb 'gray' title '+10%', "
                       "0.9*x with lines dt 3 lc rgb 'gray' title '-10%', "
                       "'fig7_scatter.dat' using 1:2 with points pt 7 ps 1.5 title 'tvvr pipeline', "
                       "'' using 1:3 with points pt 6 ps 1.5 title 'paper (4.3)'\n");
            scripts.push_back("fig7_scatter.gp");
            pngs.push_back("fig7_scatter.png");
        }
    }

    // Table 1: per-frame busy time of one node by stage, per group size (the L = 1 run of each P
    // gives group size P; other group sizes from the runs that have them).
    {
        std::map<int, const sweep_summary*> by_size;
        for (const auto& r : in.measured) {
            if (r.key.automatic) continue;
            auto& slot = by_size[r.group_size];
            if (!slot || (r.key.L == 1 && slot->key.L != 1)) slot = &r;
        }
        if (!by_size.empty()) {
            std::string dat = "# group_size receive init raycast composite deliver\n";
            for (const auto& [p, r] : by_size)
                dat += std::to_string(p) + " " + g(r->receive.median * 1e3) + " " + g(r->init.median * 1e3) + " " +
                       g(r->raycast.median * 1e3) + " " + g(r->composite.median * 1e3) + " " +
                       g(r->deliver.median * 1e3) + "\n";
            write_file(dir / "table1.dat", dat);
            write_file(dir / "table1.gp",
                       std::string(preamble) + "set output 'table1_breakdown.png'\nset style data histograms\n"
                       "set style histogram rowstacked\nset style fill solid 0.8 border -1\nset boxwidth 0.6\n"
                       "set xlabel 'nodes in the group'\nset ylabel 'busy time per frame per node (ms)'\n"
                       "set title 'Per-node time per frame by stage (Table 1)'\n"
                       "plot 'table1.dat' using 3:xtic(1) title 'init', '' using 4 title 'ray cast', "
                       "'' using 5 title 'composite', '' using 2 title 'receive', '' using 6 title 'deliver'\n");
            scripts.push_back("table1.gp");
            pngs.push_back("table1_breakdown.png");
        }
    }

    std::vector<std::string> made;
    for (std::size_t i = 0; i < scripts.size(); ++i) {
        if (run_gnuplot(dir, scripts[i]) && fs::exists(dir / pngs[i]))
            made.push_back(pngs[i]);
        else
            std::fprintf(stderr, "tvvr-bench: gnuplot failed on %s (see %s.log); the script is left in %s\n",
                         scripts[i].c_str(), scripts[i].c_str(), dir_name.c_str());
    }
    return made;
}

}  // namespace tvvr::bench
