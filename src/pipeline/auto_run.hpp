// -L auto as a regroup policy: a small state machine that run_animation runs from the plan. Its
// first frames are the calibration (rendered for real under each L), the costs are remembered
// between runs, and the nodes regroup to a better L between two frames without stopping.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "metrics/metrics.hpp"
#include "model/calibration_cache.hpp"
#include "model/choose.hpp"
#include "pipeline/plan.hpp"

namespace tvvr::pipeline {

// One change of L during the run.
struct partition_change {
    int after_frames = 0;  // frames of the run distributed before it: frame after_frames is the first at `to`
    int from = 0, to = 0;
    std::string why;
};

// What the policy did in a run (result::regroup).
struct regroup_report {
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
    int final_L() const { return changes.empty() ? initial_L : changes.back().to; }
};

// The cache key of a run of `plan`: the machine, P, the volume, the image, the sampling, the
// distribution, sync, compositor and I/O (model/calibration_cache.hpp).
model::cache_key cache_key_of(const run_plan& plan);

// -L auto's choice of each frame's L (a plan with flow.auto_partitions(), settings in
// flow.regroup). The host's thread drives it, with two inputs in the run's order:
//  - L_of(frame) before it distributes the frame at that position (0, 1, 2, ...): its L;
//  - step(record) when a frame has appeared: what it measured goes into the model; the L it
//    returns is the one the frames distributed next take.
// States:
//  - calibrating: without a usable cached calibration (cache_key_of(plan), not stale, not
//    foreign, unless `recalibrate`), the first frames are the calibration: for each allowed L in
//    turn (the most groups first), a few frames per group rendered and written for real at that L;
//  - awaiting_calibration: its frames are all distributed; the frames go on at its last L until
//    they have appeared (or the in-flight bound has passed: a skipped step never appears), then
//    model::calibrate_pipelined, predict_pipeline and the criterion choose L for the rest;
//  - settled: every `interval` frames the costs measured since the last check replace the
//    model's for the current group size (the other sizes drift by the same factors); a cached
//    calibration starts here, L chosen before the first frame;
//  - confirming: a check predicted another L faster by more than the hysteresis, counting a cold
//    first step per group; at `confirmations` checks in a row the next frame goes under it
//    (settled again), and a check that does not agree goes back to settled.
// The frames already sent finish under their own L, so no frame is lost or rendered twice. Not
// thread-safe: one thread (the host's) calls it.
class regroup_policy {
public:
    enum class state { calibrating, awaiting_calibration, settled, confirming };

    // Reads the cache (plan.flow.regroup.cache; none when empty). `force` is the test hook
    // (run_hooks::force_partitions): called every 2 L frames after the calibration with the frame
    // and the current L, a non-zero return is the L to move to, and the policy's own checks stop.
    explicit regroup_policy(const run_plan& plan, std::function<int(int, int)> force = {});

    // The L of the run's first frame.
    int first_L() const { return L_; }
    // The L of the frame at position `frame`, asked once per frame in increasing order.
    int L_of(int frame);
    // A frame of the run has appeared (its `partitions` filled in): returns the L of the frames
    // distributed from now on.
    int step(const metrics::frame_record& r);
    // After the run: measures its last stretch and stores what the run measured in the cache
    // (not when it failed or was stopped). Returns the report.
    const regroup_report& finish(bool stopped);

    state current() const { return state_; }
    const regroup_report& report() const { return out_; }
    int checks_interval() const { return interval_; }  // frames between two checks once settled
    int calibration_end() const { return calibration_end_; }  // frames of the calibration's stretches

private:
    struct measured {
        int group_size = 0;
        model::step_cost cost;
        double cold_s = 0, setup_s = 0;
    };
    struct segment {
        int L, begin, end;  // the calibration's frames at positions [begin, end) under L
    };

    model::sweep predicted(int remaining, int current) const;
    double value(const model::prediction& r) const;
    int first_choice(int remaining, int current);
    metrics::run_log frames_of(int begin, int end, int L) const;
    measured measure(const metrics::run_log& log, int group_size) const;
    void decide_after_calibration(int f, bool apply);
    void check(int f);

    const run_plan& plan_;
    const regroup_settings& set_;
    std::function<int(int, int)> force_;
    int N_ = 0, P_ = 0;
    std::vector<int> Ls_;    // the L this run may take, ascending
    std::vector<int> reads_;  // by position: steps read by each frame (run_reads)
    std::map<int, int> position_;  // timeline frame number -> position in the run
    model::cache_key key_;
    model::cached_calibration known_;  // what the cache held and this run measured
    model::calibration model_;         // the model the decisions use: the calibration, drifted by what the run measures
    std::vector<segment> calibration_;
    int calibration_end_ = 0;
    std::vector<metrics::frame_record> appeared_;
    std::vector<measured> ran_;  // every stretch's measurement, for the cache
    state state_ = state::settled;
    int L_ = 0;
    int distributed_ = 0;  // frames distributed so far (L_of's calls)
    int window_ = 0;       // the position where the current stretch of measurement began
    int pending_ = 0, seen_ = 0;  // the better L the last checks predicted, and at how many in a row
    int interval_ = 0;
    regroup_report out_;
};

}  // namespace tvvr::pipeline
