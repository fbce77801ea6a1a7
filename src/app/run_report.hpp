// What tvvr render says after a run: warnings, the summary lines, and the --metrics/--summary CSVs.
#pragma once

#include <string>
#include <vector>

#include "app/render_options.hpp"
#include "pipeline/animator.hpp"
#include "pipeline/plan.hpp"

namespace tvvr::app {

struct run_report {
    const render_args& a;
    const pipeline::run_plan& plan;
    const pipeline::result& r;
    std::string dataset_label;
    bool auto_l = false;       // -L auto chose plan.part.groups()
    double calibration_s = 0;  // what that choice took
};

// The --summary row's columns: these run options, then metrics::summary_derived_columns().
inline constexpr const char* summary_option_columns[] = {
    "P",      "L",      "K",          "image",         "distribution", "sync",    "compositor", "io",
    "bandwidth_mbps", "direct", "pinned", "partitions", "calibration_s", "dataset", "cores",
    // Memory: the budget the plan was checked against, and the process's peak resident set
    // (VmHWM, read when the report is written: the scan, the run and everything before it).
    "memory_budget_bytes", "peak_rss_bytes"};
std::vector<std::string> summary_columns();

// Writes --metrics and --summary (exactly the frames that appeared, also when the run failed or
// was stopped), prints the summary unless --quiet, and the skipped steps. Rethrows the run's
// failure (main prints it as one line); else returns the exit status: 0, or 128 + the signal.
int report_run(const run_report& rep);

}  // namespace tvvr::app
