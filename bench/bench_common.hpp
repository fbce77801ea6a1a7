// What every benchmark row carries: the machine, the statistics of repeats, one CSV writer.
#pragma once

#include <chrono>
#include <cstdio>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include <CLI/CLI.hpp>

namespace tvvr::bench {

// The machine a row was measured on: cores online, CPU model, kernel.
struct machine_info {
    int cores = 0;
    std::string cpu;
    std::string kernel;
};
machine_info this_machine();

// Median and spread (max - min) of repeated measurements; the spread is the honest noise figure.
struct stats {
    double median = 0, min = 0, max = 0;
    int n = 0;
    double spread() const { return max - min; }
};
stats summarize(std::vector<double> xs);

// Appends rows to a CSV file; writes the header when the file is new or empty.
// Every row starts with the machine columns: cores,cpu,kernel.
class csv_writer {
public:
    csv_writer(const std::string& path, const std::string& header);  // header without machine columns
    ~csv_writer();
    csv_writer(const csv_writer&) = delete;
    csv_writer& operator=(const csv_writer&) = delete;
    void row(const std::string& fields);  // comma-separated, already formatted
private:
    std::FILE* f_ = nullptr;
    std::string machine_prefix_;
};

inline double now_s() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// ---- sweeps over partitionings (bench_sweep.cpp, sweep_table.cpp, plots.cpp, bench_paper.cpp)

// What makes runs of a sweep the same configuration (a group of repeats).
struct sweep_key {
    int P = 1, L = 1, K = 0;
    std::string distribution = "bricks", sync = "dataflow";
    double bandwidth_mbps = 0;
    bool automatic = false;  // -L auto: calibration + the chosen L (L is then the chosen one)
    auto tie() const { return std::tie(P, automatic, K, distribution, sync, bandwidth_mbps, L); }
    bool operator<(const sweep_key& o) const { return tie() < o.tie(); }
    bool operator==(const sweep_key& o) const { return tie() == o.tie(); }
};

// One measured run and what the model predicted for it from the calibration of the same
// repeat. Times in seconds since the run started.
struct sweep_run {
    sweep_key key;
    int repeat = 0;
    int group_size = 1;       // P / L
    int frames = 0;           // N
    std::string image, io, dataset;
    bool pinned = false;
    // measured (metrics::derive)
    double startup_s = 0, overall_s = 0, interframe_s = 0, gap_max_s = 0, gap_spread_s = 0;
    double t_io_s = 0, t_or_s = 0, node_utilisation = 0, io_utilisation = 0;
    // per frame on one node, mean over the nodes: busy seconds / frames the node's group rendered
    double receive_s = 0, init_s = 0, raycast_s = 0, composite_s = 0, deliver_s = 0;
    // predicted: tvvr's pipeline (model::simulate_queued) and the paper's machine (exact (4.3)
    // for K = 0, the unbounded read-ahead bound for K >= 1); both plus the set-up time
    double pred_overall_s = 0, pred_startup_s = 0, pred_interframe_s = 0;
    double paper_overall_s = 0, paper_startup_s = 0;
    double setup_s = 0;        // before the first read, from the calibration runs
    double calibration_s = 0;  // wall time of this repeat's calibration (counted in auto rows)
    double cal_t_io = 0, cal_t_or = 0, cal_t_read = 0;  // calibration of group size P / L
};

// Median, min and max over the repeats of one configuration.
struct sweep_summary {
    sweep_key key;
    int group_size = 1, frames = 0, n = 0;
    stats overall, startup, interframe, t_io, t_or, gap_max;
    stats receive, init, raycast, composite, deliver;
    stats pred_overall, pred_startup, pred_interframe, paper_overall, calibration;
    stats cal_t_io, cal_t_or, cal_t_read;
    // measured overall, calibration included for automatic rows
    stats overall_with_calibration;
    double pred_error() const { return overall.median > 0 ? pred_overall.median / overall.median - 1 : 0; }
    double paper_error() const { return overall.median > 0 ? paper_overall.median / overall.median - 1 : 0; }
};

// Groups runs by key (in key order) and summarises every figure. Pure; tested.
std::vector<sweep_summary> summarize_sweep(const std::vector<sweep_run>& runs);

// The CSV schemas (docs/benchmarks.md): header (without the machine columns) and one row.
std::string sweep_run_header();
std::string sweep_run_fields(const sweep_run& r);
std::string sweep_summary_header();
std::string sweep_summary_fields(const sweep_summary& s);

// Reads a run CSV written by the sweep (with the machine columns) back into runs, so the
// summaries and plots can be redone from a file. Throws tvvr::error for a bad file.
std::vector<sweep_run> read_sweep_runs(const std::string& path);

// The fixed L of the best median overall time in `rows` for (P, K, distribution, sync,
// bandwidth) of `like`, among non-automatic rows; nullptr when there is none.
const sweep_summary* best_fixed(const std::vector<sweep_summary>& rows, const sweep_key& like);

// What one sweep runs (bench_sweep.cpp): every L of P (or those listed), for each read-ahead,
// distribution and sync variant, `repeat` times, each repeat after a fresh calibration.
struct sweep_config {
    std::vector<std::string> inputs;
    int P = 2;
    std::vector<int> partitions;              // empty: every L dividing P
    std::vector<int> readahead{0};
    std::vector<std::string> distributions{"bricks"};
    std::vector<std::string> syncs{"dataflow"};
    double bandwidth_mbps = 0;
    int repeat = 3;
    int steps = 0;                             // the first N steps; 0: all
    std::string image = "256x256";
    int calibration_steps = 4;                 // steps per group in the calibration run of each L
    bool automatic = true;                     // also run -L auto (calibration + chosen L)
    std::string out_dir;                       // non-empty: write frames there (EXR)
    std::string calibration_csv;               // non-empty: the first repeat's calibration per variant
    bool quiet = false;
};

// Runs the sweep and returns its runs; each run is also appended to `csv` when given, as it ends.
std::vector<sweep_run> run_sweep(const sweep_config& cfg, csv_writer* csv);

// Writes gnuplot data and scripts for the figures into dir and runs gnuplot on them; returns
// the PNG files written (names relative to dir). Figures without data are skipped; a missing
// gnuplot leaves the scripts and says so on stderr.
struct plot_inputs {
    std::vector<sweep_summary> measured;   // from sweeps on this machine
    std::vector<sweep_summary> simulated;  // predicted only (P beyond the machine): pred_* filled
    int fig6_P = 2;                        // the P of the Fig. 6 panel
    std::string about;                     // data size, I/O limit and machine, for every title
};
std::vector<std::string> write_plots(const std::string& dir, const plot_inputs& in);

// Subcommands, one per file.
void add_runtime_bench(CLI::App& app, int& status);
void add_io_bench(CLI::App& app, int& status);
void add_render_bench(CLI::App& app, int& status);
void add_soak_bench(CLI::App& app, int& status);
void add_sweep_bench(CLI::App& app, int& status);
void add_plot_bench(CLI::App& app, int& status);
void add_paper_bench(CLI::App& app, int& status);
void add_regroup_bench(CLI::App& app, int& status);
void add_codec_bench(CLI::App& app, int& status);

}  // namespace tvvr::bench
