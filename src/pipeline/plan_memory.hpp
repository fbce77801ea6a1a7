#pragma once
// The run's memory: what a plan needs at most, by kind, and fitting it to the budget (read-ahead
// shrinks first). Internal to src/pipeline: make_plan calls it once the flow is sized.
#include "pipeline/plan.hpp"

namespace tvvr::pipeline {

// The read-ahead pool and the frames-in-flight bound, which follow K (p.io.readahead).
void size_read_ahead(run_plan& p);

// Refuse before anything is allocated, and fit the memory budget: the run's need with the K
// asked for, else with K lowered one by one, else refused with one line naming the least the
// run needs (at K = 0). Sets p.memory_budget, p.budget_given and p.memory_bytes.
void fit_memory(const series& s, const options& o, run_plan& p);

}  // namespace tvvr::pipeline
