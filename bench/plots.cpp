// The paper's figures from sweep summaries: gnuplot data files and scripts, rendered to PNG.
#include <algorithm>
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

// One colour per line, never repeated within a figure (gnuplot's default cycle repeats after 8
// and gives measured and simulated curves of one P the same colour).
const char* colour(int i) {
    static const char* c[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf",
                              "#7f7f7f", "#bcbd22", "#000000", "#aec7e8"};
    return c[static_cast<std::size_t>(i) % (sizeof c / sizeof c[0])];
}

std::string lc(int i) { return std::string(" lc rgb '") + colour(i) + "'"; }
// Labels take a text colour; gnuplot 5.4 refuses `lc` after `with labels`.
std::string tc(int i) { return std::string(" tc rgb '") + colour(i) + "'"; }
// Where line i's point labels go: above the point, shifted left or right by line, so that the
// labels of two P whose points coincide (P = 2 and 4 at L = 1, say) do not print over each other.
std::string label_offset(int i) {
    static const char* o[] = {"0,1", "-3,1", "3,1", "0,-1", "-3,-1", "3,-1"};
    return o[static_cast<std::size_t>(i) % (sizeof o / sizeof o[0])];
}

// A point's label, P and L, as a quoted data column.
std::string label(int P, int L) { return "\"P" + std::to_string(P) + " L" + std::to_string(L) + "\""; }

// The title, with the data size and I/O limit on one line and the machine on the next (the
// about text's "; "), so that no line is wider than the figure (a long one was cut at both ends).
std::string titled(const std::string& what, const plot_inputs& in) {
    std::string about = in.about;
    for (std::size_t at; (at = about.find("; ")) != std::string::npos;) about.replace(at, 2, "\\n");
    return "set title \"" + what + (about.empty() ? "" : "\\n" + about) + "\" noenhanced\n";
}

const char* preamble =
    "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) { set terminal pngcairo size 900,600 font 'sans,11' } "
    "else { set terminal png size 900,600 }\n"
    // noenhanced: "simulate_queued" in a key is a name, not a subscript. The key goes below, so
    // the plot and its title have the figure's whole width.
    "set termoption noenhanced\nset datafile missing 'NaN'\nset key outside below\nset grid\n";

bool run_gnuplot(const fs::path& dir, const std::string& script) {
    const std::string cmd = "cd '" + dir.string() + "' && gnuplot '" + script + "' 2> '" + script + ".log'";
    return std::system(cmd.c_str()) == 0;
}

}  // namespace

std::vector<std::string> write_plots(const std::string& dir_name, const plot_inputs& in) {
    const fs::path dir(dir_name);
    fs::create_directories(dir);
    std::vector<std::string> scripts, pngs;

    // Fig. 5: overall time against L, measured (median, min-max) and simulated in two figures,
    // linear time from zero, every point labelled with its P and L.
    for (const bool simulated : {false, true}) {
        const auto& source = simulated ? in.simulated : in.measured;
        std::string plot;
        int line = 0;
        for (int P : processors_of(source)) {
            const auto rows = fixed_of(source, P);
            if (rows.empty()) continue;
            std::string dat = "# L overall_median overall_min overall_max predicted label\n";
            for (const auto* r : rows) {
                const double y = simulated ? r->pred_overall.median : r->overall.median;
                dat += std::to_string(r->key.L) + " " + g(y) + " " + g(simulated ? y : r->overall.min) + " " +
                       g(simulated ? y : r->overall.max) + " " + g(r->pred_overall.median) + " " + label(P, r->key.L) + "\n";
            }
            const std::string f = std::string(simulated ? "fig5_simulated_P" : "fig5_measured_P") + std::to_string(P) + ".dat";
            write_file(dir / f, dat);
            plot += std::string(plot.empty() ? "" : ", ") + "'" + f + "' using 1:2" +
                    (simulated ? std::string(" with linespoints lw 2 pt 7") : std::string(":3:4 with yerrorlines lw 2 pt 7")) +
                    lc(line) + " title 'P = " + std::to_string(P) + (simulated ? " simulated" : " measured") + "', '" + f +
                    "' using 1:2:6 with labels offset " + label_offset(line) + " font ',9'" + tc(line) + " notitle";
            ++line;
        }
        if (plot.empty()) continue;
        const std::string png = simulated ? "fig5_simulated_vs_L.png" : "fig5_overall_vs_L.png";
        const std::string gp = simulated ? "fig5_simulated.gp" : "fig5.gp";
        write_file(dir / gp, std::string(preamble) + "set output '" + png + "'\n" +
                                 "set logscale x 2\nset yrange [0:*]\nset offsets graph 0.05, graph 0.05, graph 0.08, 0\n"
                                 "set xlabel 'partitions L'\nset ylabel 'overall time (s)'\n" +
                                 titled(simulated ? "Overall time against L (Fig. 5), simulated (tvvr model), N = P"
                                                  : "Overall time against L (Fig. 5), measured: median, min-max",
                                        in) +
                                 "plot " + plot + "\n");
        scripts.push_back(gp);
        pngs.push_back(png);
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
                   std::string(preamble) + "set output 'fig6_criteria_vs_L.png'\nset logscale x 2\nset offsets graph 0.05, graph 0.05, graph 0.08, 0\n"
                   "set xlabel 'partitions L'\nset ylabel 'time (s)'\nset y2label 'inter-frame delay (s)'\n"
                   "set ytics nomirror\nset y2tics\nset yrange [0:*]\nset y2range [0:*]\n" +
                   titled("Start-up, overall and inter-frame against L, P = " + P + " (Fig. 6): measured solid, predicted dashed", in) +
                   "plot 'fig6.dat' using 1:2:3:4 with yerrorlines lw 2 pt 7" + lc(0) + " title 'overall measured', "
                   "'' using 1:5:6:7 with yerrorlines lw 2 pt 5" + lc(1) + " title 'start-up measured', "
                   "'' using 1:8:9:10 axes x1y2 with yerrorlines lw 2 pt 9" + lc(2) + " title 'inter-frame measured (right)', "
                   "'' using 1:11 with linespoints dt 2 pt 6" + lc(3) + " title 'overall predicted', "
                   "'' using 1:12 with linespoints dt 2 pt 4" + lc(4) + " title 'start-up predicted', "
                   "'' using 1:13 axes x1y2 with linespoints dt 2 pt 8" + lc(5) + " title 'inter-frame predicted (right)'\n");
        scripts.push_back("fig6.gp");
        pngs.push_back("fig6_criteria_vs_L.png");
        write_file(dir / "fig7.gp",
                   std::string(preamble) + "set output 'fig7_measured_vs_predicted.png'\nset logscale x 2\nset offsets graph 0.05, graph 0.05, graph 0.08, 0\n"
                   "set xlabel 'partitions L'\nset ylabel 'overall time (s)'\nset yrange [0:*]\n" +
                   titled("Measured against predicted overall time, P = " + P + " (Fig. 7)", in) +
                   "plot 'fig6.dat' using 1:2:3:4 with yerrorlines lw 2 pt 7" + lc(0) + " title 'measured (median, min-max)', "
                   "'' using 1:11 with linespoints lw 2 dt 2 pt 6" + lc(1) + " title 'predicted: tvvr pipeline', "
                   "'' using 1:14 with linespoints lw 2 dt 3 pt 4" + lc(2) + " title 'predicted: paper (4.3)'\n");
        scripts.push_back("fig7.gp");
        pngs.push_back("fig7_measured_vs_predicted.png");
    }

    // Every measured configuration: predicted against measured, with y = x.
    {
        std::string dat = "# measured_overall predicted_overall paper_overall P L label\n";
        int n = 0;
        double top = 0;  // one range for both axes, so that y = x is the diagonal
        for (const auto& r : in.measured)
            if (!r.key.automatic) {
                for (double v : {r.overall.median, r.pred_overall.median, r.paper_overall.median})
                    if (std::isfinite(v)) top = std::max(top, v);
                dat += g(r.overall.median) + " " + g(r.pred_overall.median) + " " + g(r.paper_overall.median) + " " +
                       std::to_string(r.key.P) + " " + std::to_string(r.key.L) + " " + label(r.key.P, r.key.L) + "\n";
                ++n;
            }
        if (n > 0) {
            write_file(dir / "fig7_scatter.dat", dat);
            write_file(dir / "fig7_scatter.gp",
                       std::string(preamble) + "set output 'fig7_scatter.png'\nset xlabel 'measured overall (s)'\n"
                       "set ylabel 'predicted overall (s)'\nset size ratio -1\nset xrange [0:" + g(1.1 * top) +
                       "]\nset yrange [0:" + g(1.1 * top) + "]\n"
                       + titled("Every measured configuration against its prediction", in) +
                       "plot x with lines lc rgb 'gray' title 'y = x', 1.1*x with lines dt 3 lc rgb 'gray' title '+10%', "
                       "0.9*x with lines dt 3 lc rgb 'gray' title '-10%', "
                       "'fig7_scatter.dat' using 1:2 with points pt 7 ps 1.5" + lc(0) + " title 'tvvr pipeline (simulate_queued)', "
                       "'' using 1:3 with points pt 6 ps 1.5" + lc(1) + " title 'paper (4.3)', "
                       "'' using 1:2:6 with labels offset 0,1 font ',9'" + tc(0) + " notitle\n");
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
                       + titled("Per-node time per frame by stage (Table 1)", in) +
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
