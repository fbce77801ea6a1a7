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
    int L = 0;                 // the L the run ended with (-L auto: its last choice)
    double calibration_s = 0;  // what -L auto's calibration took
};

// Writes --metrics and --summary (exactly the frames that appeared, also when the run failed or
// was stopped), prints the summary unless --quiet, and the skipped steps. Rethrows the run's
// failure (main prints it as one line); else returns the exit status: 0, or 128 + the signal.
int report_run(const run_report& rep);

}  // namespace tvvr::app
