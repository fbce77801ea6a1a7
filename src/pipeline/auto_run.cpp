// -L auto's regroup policy: its first frames are the calibration (each L in turn), the costs they
// measure choose L, checks during the run move it, the cache keeps them.
#include "pipeline/auto_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>

#include "common/error.hpp"
#include "common/format_number.hpp"
#include "pipeline/auto_partition.hpp"

namespace tvvr::pipeline {

namespace {


const model::prediction* row_of(const model::sweep& s, int L) {
    for (const auto& r : s.rows)
        if (r.L == L) return &r;
    return nullptr;
}

}  // namespace

model::cache_key cache_key_of(const run_plan& plan) {
    const series& s = *plan.input;
    const camera_params& cam = plan.view.camera;
    const render::render_options& ro = plan.view.render;
    char dims[64], image[32];
    std::snprintf(dims, sizeof dims, "%lldx%lldx%lld", static_cast<long long>(s.dims.x), static_cast<long long>(s.dims.y),
                  static_cast<long long>(s.dims.z));
    std::snprintf(image, sizeof image, "%dx%d", cam.width, cam.height);
    model::cache_key key = {{"machine", model::machine_id()},
            {"P", std::to_string(plan.flow.processors)},
            {"dims", dims},
            {"type", std::string(scalar_name(s.type))},
            {"image", image},
            {"step", format_g(ro.step_voxels)},
            {"shading", ro.shaded ? "on" : "off"},
            {"sampling", std::string(name_in(render::sampling_names, render::sampling_of(ro)))},
            {"ert", format_g(ro.ert)},
            {"transfer_function", plan.view.transfer_function.preset_or_path},
            {"distribution", distribution_name(plan.flow.dist)},
            {"sync", sync_name(plan.flow.sync)},
            {"compositor", std::to_string(static_cast<int>(plan.flow.compositor))},
            {"io", std::to_string(static_cast<int>(plan.io.backend)) + (plan.io.direct ? " direct" : "") + " " +
                       format_g(plan.io.bandwidth_mbps) + " MB/s"}};
    // A compressed store's steps cost a decode (on the nodes, or the host's with bricks and
    // slices) and read less: its costs are not a raw store's. Raw inputs keep their key as it was.
    if (s.bricked && s.bricked->compressed()) key.emplace_back("codec", codec_text(s.bricked->codec));
    return key;
}

namespace {

// With the test hook, frames between two forced moves, per group.
constexpr int force_interval = 2;

}  // namespace

regroup_policy::regroup_policy(const run_plan& plan, std::function<int(int, int)> force)
    : plan_(plan), set_(plan.flow.regroup), force_(std::move(force)), N_(plan.frames()), P_(plan.flow.processors),
      Ls_(plan.flow.allowed_L), reads_(run_reads(plan)), key_(cache_key_of(plan)) {
    for (int f = 0; f < N_; ++f) position_[plan.point(f).number] = f;
    bool have = false;
    if (!set_.cache.empty()) {
        out_.cache_file = model::cache_file(set_.cache, key_);
        if (!set_.recalibrate) {
            const std::int64_t now =
                std::chrono::duration_cast<std::chrono::seconds>(std::chrono::system_clock::now().time_since_epoch()).count();
            auto got = model::load_cached(set_.cache, key_, now, set_.cache_max_age_s);
            out_.cache = got.status;
            out_.cache_warning = got.warning;
            if (got.entry) {
                known_ = std::move(*got.entry);
                have = std::all_of(Ls_.begin(), Ls_.end(), [&](int L) { return known_.cal.has(P_ / L); });
                if (!have) {
                    out_.cache = model::cache_status::foreign;
                    out_.cache_warning = out_.cache_file.string() + ": lacks a group size of P = " + std::to_string(P_) +
                                         "; ignoring the cached calibration";
                }
            }
        }
    }
    model_ = known_.cal;

    // The calibration (without a usable cache): each L in turn, `k` frames per group, at most a
    // third of the run; they are frames of the run, rendered under that L inside the one pipeline.
    // The most groups first: their one-node groups hold the largest bricks, and each later L's
    // smaller bricks fit in the memory the nodes keep (render::init_brick reuses it), so only the
    // run's first frames page-fault. Ascending, every change of L grew the bricks: at P = 4 a
    // first run was 6% slower than a cached one on 32 steps.
    if (!have) {
        int sum = 0;
        for (int L : Ls_) sum += L;
        const int k = std::clamp(N_ / (3 * sum), 2, std::max(2, set_.calibration_steps));
        int f = 0;
        for (auto it = Ls_.rbegin(); it != Ls_.rend(); ++it) {
            if (f >= N_) break;
            const int n = std::min(k * *it, N_ - f);
            calibration_.push_back({*it, f, f + n});
            f += n;
        }
    }
    calibration_end_ = calibration_.empty() ? 0 : calibration_.back().end;
    interval_ = std::max(8 * Ls_.back(), (N_ - calibration_end_) / 6);
    if (calibration_.empty()) {
        state_ = state::settled;
        L_ = first_choice(N_, 0);
    } else {
        state_ = state::calibrating;
        L_ = calibration_.front().L;
    }
    out_.initial_L = L_;
}

// Every L predicted for the `remaining` frames; `current` (0: none, the run has not started) is
// warm, every other L pays a cold first step per group (fresh bricks of another size, and the
// frames of the old partitioning still draining).
model::sweep regroup_policy::predicted(int remaining, int current) const {
    const std::vector<int> left(reads_.end() - std::min<std::ptrdiff_t>(remaining, static_cast<std::ptrdiff_t>(reads_.size())),
                                reads_.end());
    model::sweep sw = predict_pipeline(model_, plan_.flow, plan_.io.readahead, left);
    for (auto& r : sw.rows) {
        double extra = current == 0 ? known_.setup_s : 0.0;
        if (r.L != current) extra += known_.cold_s.count(r.group_size) ? known_.cold_s.at(r.group_size) : 0.0;
        r.overall_s += extra;
        r.startup_s += extra;
    }
    // Only partitionings this run may take (direct: the store's).
    std::erase_if(sw.rows, [&](const model::prediction& r) { return std::find(Ls_.begin(), Ls_.end(), r.L) == Ls_.end(); });
    return sw;
}

double regroup_policy::value(const model::prediction& r) const {
    return set_.criterion == model::criterion::overall   ? r.overall_s
           : set_.criterion == model::criterion::startup ? r.startup_s
                                                         : r.interframe_s;
}

int regroup_policy::first_choice(int remaining, int current) {
    const model::sweep sw = predicted(remaining, current);
    if (sw.rows.empty()) return current == 0 ? Ls_.back() : current;
    const model::prediction& best = model::choose(sw.rows, set_.criterion);
    char why[256];
    std::snprintf(why, sizeof why,
                  "L = %d (groups of %d) minimises the predicted %s time of the %d frames left: %.3f s overall, "
                  "%.3f s start-up, %.4f s between frames",
                  best.L, best.group_size, std::string(model::criterion_name(set_.criterion)).c_str(), remaining, best.overall_s,
                  best.startup_s, best.interframe_s);
    out_.why = why;
    return best.L;
}

// The log of the frames that appeared with positions in [begin, end) under L.
metrics::run_log regroup_policy::frames_of(int begin, int end, int L) const {
    metrics::run_log log;
    log.frames_written = plan_.output.write_frames;
    for (const auto& f : appeared_) {
        const int at = position_.at(f.frame);
        if (at >= begin && at < end && f.partitions == L) log.frames.push_back(f);
    }
    return log;
}

// What one stretch of frames measured of its group size: its costs, its first step's extra time.
regroup_policy::measured regroup_policy::measure(const metrics::run_log& log, int group_size) const {
    measured m;
    m.group_size = group_size;
    m.cost = model::calibrate_pipelined({{group_size, log}}).at(group_size);
    const auto first = std::min_element(log.frames.begin(), log.frames.end(),
                                        [](const auto& a, const auto& b) { return a.read_start < b.read_start; });
    m.setup_s = first->read_start;
    m.cold_s = std::max(0.0, metrics::appears(*first, log) - first->read_start - m.cost.t_or);
    return m;
}

// The calibration's frames measured (those that appeared), and with `apply` L chosen from them
// for the frames from position f on (not with the test hook, which moves L itself).
void regroup_policy::decide_after_calibration(int f, bool apply) {
    double last = 0;
    for (const segment& c : calibration_) {
        const metrics::run_log log = frames_of(c.begin, c.end, c.L);
        if (log.frames.empty()) continue;  // every step skipped (--on-error skip)
        ran_.push_back(measure(log, P_ / c.L));
        known_.cal.set(P_ / c.L, ran_.back().cost);
        if (c.begin == 0) known_.setup_s = ran_.back().setup_s;  // only the run's first frames start cold
        known_.cold_s[P_ / c.L] = ran_.back().cold_s;
        for (const auto& r : log.frames) last = std::max(last, metrics::appears(r, log));
    }
    model_ = known_.cal;
    state_ = state::settled;
    out_.calibration_frames = f;
    out_.calibration_s = last;
    if (!apply) return;
    window_ = f;
    if (!std::all_of(Ls_.begin(), Ls_.end(), [&](int l) { return model_.has(P_ / l); })) return;
    const int chosen = first_choice(N_ - f, L_);
    out_.initial_L = chosen;
    if (chosen != L_) {
        out_.changes.push_back({f, L_, chosen, "the calibration's choice"});
        L_ = chosen;
    }
}

// The costs measured since `window_` replace the model's for the current group size; the other
// sizes drift by the same factors (the disk's for reads, the cores' for rendering). Then the
// hysteresis: another L must win by a margin, at `confirmations` checks in a row, so that noise
// (one slow stretch, a neighbour's short burst) does not make the run flap.
void regroup_policy::check(int f) {
    const int p = P_ / L_;
    const metrics::run_log log = frames_of(window_, f, L_);
    if (static_cast<int>(log.frames.size()) < 2 * L_) return;  // too few yet: look again at the next frame
    window_ = f;
    const measured m = measure(log, p);
    ran_.push_back(m);
    if (!model_.has(p)) return;
    const model::step_cost before = model_.at(p);
    const double g0 = before.t_or - before.t_io, g1 = m.cost.t_or - m.cost.t_io;
    const double read0 = std::isnan(before.t_read) ? before.t_io : before.t_read;
    const double read1 = std::isnan(m.cost.t_read) ? m.cost.t_io : m.cost.t_read;
    const double fg = g0 > 0 ? g1 / g0 : 1.0, fr = read0 > 0 ? read1 / read0 : 1.0;
    model::calibration next;
    for (const auto& [q, c] : model_.entries()) {
        if (q == p) {
            next.set(q, m.cost);
            continue;
        }
        const double rd = (std::isnan(c.t_read) ? c.t_io : c.t_read) * fr;
        const double io = rd + (c.t_io - (std::isnan(c.t_read) ? c.t_io : c.t_read));
        next.set(q, {io, io + (c.t_or - c.t_io) * fg, std::isnan(c.t_read) ? c.t_read : rd});
    }
    model_ = next;
    const model::sweep sw = predicted(N_ - f, L_);
    const model::prediction* cur = row_of(sw, L_);
    if (!cur || sw.rows.empty()) return;
    const model::prediction& best = model::choose(sw.rows, set_.criterion);
    if (best.L == L_ || !(value(best) < (1.0 - set_.hysteresis) * value(*cur))) {
        pending_ = seen_ = 0;
        state_ = state::settled;
        return;
    }
    seen_ = best.L == pending_ ? seen_ + 1 : 1;
    pending_ = best.L;
    if (seen_ < set_.confirmations) {
        state_ = state::confirming;
        return;
    }
    char why[320];
    std::snprintf(why, sizeof why,
                  "measured t_g %.4f s, t_read %.4f s at groups of %d (the model had %.4f, %.4f): L = %d predicted "
                  "%.3f s for the %d frames left, L = %d %.3f s (%d checks in a row)",
                  g1, read1, p, g0, read0, best.L, value(best), N_ - f, L_, value(*cur), seen_);
    out_.changes.push_back({f, L_, best.L, why});
    L_ = best.L;
    pending_ = seen_ = 0;
    state_ = state::settled;
}

int regroup_policy::L_of(int f) {
    distributed_ = f + 1;
    if (state_ == state::calibrating) {
        for (const segment& c : calibration_)
            if (f >= c.begin && f < c.end) {
                L_ = c.L;
                if (f + 1 == calibration_end_) state_ = state::awaiting_calibration;
                return L_;
            }
        state_ = state::awaiting_calibration;
    }
    if (state_ == state::awaiting_calibration) {
        if (force_ && window_ < calibration_end_) window_ = calibration_end_;
        // Decide once every calibration frame has appeared (step), or at most the in-flight bound
        // after its last one was distributed: a skipped step's frame never appears.
        const int bound = plan_.io.readahead + 1 + Ls_.back() * 4;
        if (f - calibration_end_ >= bound + 2) decide_after_calibration(f, !force_);
    }
    if (force_) {  // the test hook alone moves L, from the calibration's end on
        if (f - window_ >= force_interval * L_) {
            window_ = f;
            const int forced = force_(f, L_);
            if (forced > 0 && forced != L_) {
                if (std::find(Ls_.begin(), Ls_.end(), forced) == Ls_.end())
                    throw tvvr::error("force_partitions: L = " + std::to_string(forced) + " is not a valid L");
                out_.changes.push_back({f, L_, forced, "forced by the test hook"});
                L_ = forced;
            }
        }
    }
    return L_;
}

int regroup_policy::step(const metrics::frame_record& r) {
    appeared_.push_back(r);
    switch (state_) {
        case state::calibrating: break;  // its frames go on as planned
        case state::awaiting_calibration: {
            int got = 0;
            for (const auto& a : appeared_) got += position_.at(a.frame) < calibration_end_ ? 1 : 0;
            // A run no longer than its calibration has nothing left to choose for (finish measures it).
            if (got == calibration_end_ && distributed_ < N_) decide_after_calibration(distributed_, !force_);
            break;
        }
        case state::settled:
        case state::confirming:
            // Once every frame is distributed there is nothing left to choose for.
            if (!force_ && distributed_ < N_ && distributed_ - window_ >= interval_) check(distributed_);
            break;
    }
    return L_;
}

const regroup_report& regroup_policy::finish(bool stopped) {
    if (stopped) return out_;
    if (state_ == state::calibrating || state_ == state::awaiting_calibration) {
        // A run no longer than its calibration (and the wait for its frames): what it measured
        // still goes to the cache, and the L it ended with is its L.
        decide_after_calibration(N_, false);
        if (out_.changes.empty()) out_.initial_L = L_;
    } else {
        const metrics::run_log tail = frames_of(window_, N_, L_);
        if (tail.frames.size() >= 2) ran_.push_back(measure(tail, P_ / L_));
    }
    // Remember what was measured (never the drifted guesses of the sizes that did not run).
    if (!set_.cache.empty() && !ran_.empty()) {
        model::cached_calibration fresh;
        for (const auto& m : ran_) {
            fresh.cal.set(m.group_size, m.cost);
            fresh.cold_s[m.group_size] = m.cold_s;
        }
        fresh.setup_s = known_.setup_s;
        fresh.written = std::chrono::duration_cast<std::chrono::seconds>(std::chrono::system_clock::now().time_since_epoch()).count();
        try {
            model::store_cached(set_.cache, key_, model::refreshed(known_, fresh));
        } catch (const tvvr::error& e) {
            if (out_.cache_warning.empty()) out_.cache_warning = e.what();
        }
    }
    return out_;
}

}  // namespace tvvr::pipeline
