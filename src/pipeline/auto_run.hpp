// -L auto as one run: the first frames are the calibration (rendered for real under each L), the
// costs are remembered between runs, and the partitioning moves to a better L between frames.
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

struct auto_settings {
    model::criterion criterion = model::criterion::overall;
    int calibration_steps = 4;     // per group, at most; fewer on short runs (a third of the run at most)
    std::filesystem::path cache;   // the cache directory (model::cache_dir()); empty: no cache
    bool recalibrate = false;      // --recalibrate: ignore the cached calibration (and store a new one)
    std::int64_t cache_max_age_s = 7 * 86400;
    double hysteresis = 0.05;      // a new L must be predicted this much faster (after its switching cost)
    // Test hook, never set in production: called at each point where the run may change L, with
    // the frames done and the current L; a non-zero return is the L to move to.
    std::function<int(int, int)> force_partitions;
};

// One change of L during the run.
struct partition_change {
    int after_frames = 0;  // frames of the run rendered before it
    int from = 0, to = 0;
    std::string why;
};

struct auto_result {
    result run;                    // the whole run: one frame_record per frame (its L in `partitions`)
    int initial_L = 0;             // chosen after the calibration (or from the cache)
    std::vector<partition_change> changes;  // after the calibration, in order
    model::cache_status cache = model::cache_status::missing;
    std::string cache_warning;     // a refused cache file, one line
    std::filesystem::path cache_file;
    int calibration_frames = 0;    // frames rendered as the calibration (0 with a cached one)
    double calibration_s = 0;      // wall time of those frames; part of the run, not added to it
    std::string why;               // the first choice, one sentence
};

// The cache key of a run with `o` on `s`: the machine, P, the volume, the image, the sampling, the
// distribution, sync, compositor and I/O (model/calibration_cache.hpp).
model::cache_key cache_key_of(const series& s, const options& o);

// Renders every frame of `o` (o.partitions is ignored) once, choosing L as it goes:
//  - with a cached calibration for cache_key_of(s, o) (not stale, not foreign, unless
//    `recalibrate`), L is chosen before the first frame;
//  - else the first frames are the calibration: for each valid L in turn, a few frames per
//    group rendered and written for real at that L (K = 0), until the costs of every group
//    size are measured; then model::calibrate_pipelined, predict_pipeline and the criterion
//    choose L for the rest;
//  - the rest is rendered in stretches; after each, the measured costs of the current group
//    size replace the calibration's (the other sizes scaled by the same drift), and when
//    another L is predicted faster by more than the hysteresis, counting what a change costs
//    (the pipeline drains and restarts: set-up, a cold first step, one step's latency), the
//    run moves to it. Each stretch is a complete run of the pipeline, so no frame is lost or
//    rendered twice and each equals the single-node frame;
//  - the measured costs are stored back in the cache.
// Times in the merged log count from the start of the first stretch. Throws like animate()
// for bad options; a failure during the run is in result::error, as run_animation().
auto_result animate_auto(const series& s, const options& o, const auto_settings& settings, const progress_fn& on_frame = {},
                         const run_hooks& hooks = {}, const appear_fn& on_appear = {});

}  // namespace tvvr::pipeline
