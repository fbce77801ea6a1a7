// -L auto as one run of one pipeline: the first frames are the calibration (rendered for real
// under each L), the costs are remembered between runs, and the nodes regroup to a better L
// between two frames without stopping the pipeline.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "model/calibration_cache.hpp"
#include "model/choose.hpp"
#include "pipeline/animator.hpp"
#include "pipeline/options.hpp"
#include "pipeline/plan.hpp"
#include "volume/series.hpp"

namespace tvvr::pipeline {

// What the caller of animate_auto hears of the run's L, and the test hook that forces it.
struct auto_hooks {
    // Test hook, never set in production: called every 2 L frames after the calibration, with
    // the frame about to be distributed and the current L; a non-zero return is the L to move to.
    std::function<int(int, int)> force_partitions;
    // Called with the L the run renders at: on the calling thread before the first frame, then
    // on the host's thread before the first frame of each new L. The CLI records it in the
    // output directory's manifest.
    std::function<void(int)> on_partitions;
};

// One change of L during the run.
struct partition_change {
    int after_frames = 0;  // frames of the run distributed before it: frame after_frames is the first at `to`
    int from = 0, to = 0;
    std::string why;
};

struct auto_result {
    result run;                    // the whole run: one frame_record per frame (its L in `partitions`)
    int initial_L = 0;             // chosen after the calibration (or from the cache)
    // In order: the move from the calibration's last L to its choice (when they differ), then
    // every change the run's checks (or the test hook) made.
    std::vector<partition_change> changes;
    model::cache_status cache = model::cache_status::missing;
    std::string cache_warning;     // a refused cache file, one line
    std::filesystem::path cache_file;
    // Frames distributed before L was chosen from the calibration (0 with a cached one): the
    // calibration's own and those rendered at its last L while its frames were still in flight.
    int calibration_frames = 0;
    double calibration_s = 0;      // when the last calibration frame appeared (the run's clock); part of the run
    std::string why;               // the first choice, one sentence
};

// The cache key of a run of `plan`: the machine, P, the volume, the image, the sampling, the
// distribution, sync, compositor and I/O (model/calibration_cache.hpp).
model::cache_key cache_key_of(const run_plan& plan);

// Renders every frame of `plan` (made with -L auto: plan.flow.auto_partitions()) once, in one
// pipeline whose nodes regroup between frames (run_plan::may_regroup, regroup_fn), choosing L as
// it goes, by plan.flow.regroup:
//  - with a cached calibration for cache_key_of(plan) (not stale, not foreign, unless
//    `recalibrate`), L is chosen before the first frame;
//  - else the first frames are the calibration: for each valid L in turn (the most groups
//    first), a few frames per group rendered and written for real at that L, until the costs of
//    every group size are measured; the frames go on at the last L until the calibration's frames have appeared, then
//    model::calibrate_pipelined, predict_pipeline and the criterion choose L for the rest;
//  - every `interval` frames the costs measured since the last check replace the calibration's
//    for the current group size (the other sizes scaled by the same drift); when another L is
//    predicted faster by more than the hysteresis, counting a cold first step per group, at
//    `confirmations` checks in a row, the next frame is distributed under it. The frames
//    already sent finish under their own L, so no frame is lost or rendered twice, and each
//    equals the single-node frame; the read-ahead, the nodes and their buffers stay;
//  - the measured costs are stored back in the cache.
// A failure during the run is in result::error, as run_animation().
auto_result animate_auto(const run_plan& plan, const auto_hooks& ah = {}, const progress_fn& on_frame = {},
                         const run_hooks& hooks = {}, const appear_fn& on_appear = {});

}  // namespace tvvr::pipeline
