// --partitions auto: calibrate t_io(p) and t_or(p) with short runs of all P nodes as P/p groups
// of each size p, predict T(L) for every valid L, and pick the best L for a criterion.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "model/calibration.hpp"
#include "model/choose.hpp"
#include "pipeline/options.hpp"
#include "pipeline/plan.hpp"
#include "volume/series.hpp"

namespace tvvr::pipeline {

struct partition_choice {
    int L = 1;
    model::calibration cal;
    model::sweep predicted;       // by predict_pipeline, for the run's N and K
    double setup_s = 0;           // median time from run start to the first read, over the calibration runs
    std::map<int, double> cold_s; // by group size: how much longer the first step took than t_or (fresh
                                  // buffers, page faults); added to `predicted` overall and start-up
    double calibration_s = 0;     // wall time the calibration runs took
    int calibration_steps = 0;    // steps rendered per group (one run of all P nodes per group size)
    std::string why;              // one sentence for the user
};

// Steps a group's inbox holds while the group renders (model::simulate_queued's queue): one
// with bricks and direct (a data inbox of one message, taken when the node's thread is free,
// i.e. when it starts the step); none with slices (the inbox holds 16 slices, less than a
// volume, so the host finishes distributing only while the node itself receives, after its
// previous step). docs/model.md, "tvvr's pipeline".
int group_queue(distribution d);
int group_queue(const options& o);

// Predicted overall, start-up and inter-frame time of every valid L of o.processors for N
// steps with o.readahead and o.dist, from `cal`: simulate_queued with group_queue(o). The
// calibration of choose_partitions already ran all P nodes (sharing cores where they outnumber
// them), so no scaling is applied; for a calibration of groups measured alone on a machine with
// fewer cores than P, scale it with model::on_shared_cores first.
model::sweep predict_pipeline(const model::calibration& cal, const options& o, int N);
// The same for a run whose frames are not its steps: reads[f], the steps the frame at position f
// reads first (run_reads), so T(L) counts N_steps reads and N_frames renders.
model::sweep predict_pipeline(const model::calibration& cal, const options& o, const std::vector<int>& reads);
// The same for the flow `f` with read-ahead `readahead` (a run plan's).
model::sweep predict_pipeline(const model::calibration& cal, const flow_settings& f, int readahead, const std::vector<int>& reads);

// The steps each frame of the run o describes (its timeline, o.only_frames) reads first, by
// position: 1 for each when frames are steps; 0 for a frame whose steps an earlier one read.
std::vector<int> run_reads(const series& s, const options& o);
// The same for the frames of `plan`.
std::vector<int> run_reads(const run_plan& plan);

// Runs, for every group size p dividing o.processors, the pipeline with all P nodes as L = P / p
// groups, K = 0 and no output on the first `steps` x L steps of `s` (`steps` per group),
// calibrates with model::calibrate_pipelined (warm steps, inbox waits excluded, each group's
// steps on their own), predicts every valid L for the whole run (predict_pipeline, N = the
// steps to render, K = o.readahead), and chooses L for criterion `c` (ties to the smallest L).
partition_choice choose_partitions(const series& s, const options& o, model::criterion c, int steps = 4);

}  // namespace tvvr::pipeline
