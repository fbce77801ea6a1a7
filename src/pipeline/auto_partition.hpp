// --partitions auto: calibrate t_io(p) and t_or(p) with short one-partition runs, predict T(L)
// for every valid L, and pick the best L for a criterion.
#pragma once

#include <string>
#include <vector>

#include "model/calibration.hpp"
#include "model/choose.hpp"
#include "pipeline/options.hpp"
#include "volume/series.hpp"

namespace tvvr::pipeline {

struct partition_choice {
    int L = 1;
    model::calibration cal;
    model::sweep predicted;       // by the simulator, for the run's N and K
    double calibration_s = 0;     // wall time the calibration runs took
    int calibration_steps = 0;    // steps rendered per group size
    std::string why;              // one sentence for the user
};

// Runs, for every group size p dividing o.processors, the pipeline with P = p, L = 1, K = 0
// and no output on each of the first `steps` steps of `s` alone (the paper's one-partition
// runs, one volume at a time), calibrates (medians, so a cold first step does not count)
// from their logs, simulates every valid L for the whole run (N = the steps to render, K =
// o.readahead), and chooses L for criterion `c` (ties to the smallest L).
partition_choice choose_partitions(const series& s, const options& o, model::criterion c, int steps = 3);

}  // namespace tvvr::pipeline
