// make_plan(): every check of a run's options and every size derived from them, in one place.
#include "pipeline/plan.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <system_error>

#include "common/checked.hpp"
#include "common/divisors.hpp"
#include "common/error.hpp"
#include "common/memory.hpp"

namespace tvvr::pipeline {
namespace {

std::string list(const std::vector<int>& v) {
    std::string out;
    for (int x : v) out += (out.empty() ? "" : ", ") + std::to_string(x);
    return out;
}

}  // namespace

runtime::partition check_partition(int P, int L) {
    if (P < 1) throw tvvr::error("-P " + std::to_string(P) + ": the number of processors must be at least 1");
    if (L < 1 || L > P || P % L != 0)
        throw tvvr::error("-L " + std::to_string(L) + ": the number of partitions must divide P = " +
                          std::to_string(P) + "; valid values: " + list(divisors(P)));
    return runtime::partition(P, L);
}

namespace {

void check_output_dir(const std::filesystem::path& dir) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) throw tvvr::error(dir.string() + ": cannot create the output directory: " + ec.message());
    if (::access(dir.c_str(), W_OK) != 0) throw tvvr::error(dir.string() + ": the output directory is not writable");
}

// Refuse before anything is allocated: the read-ahead pool holds `pool_steps` whole steps (and
// the step being decoded), and each group's bricks hold about 12 bytes a voxel after init
// (values and gradients).
std::uint64_t check_memory(const series& s, const run_plan& p) {
    const std::uint64_t voxels = static_cast<std::uint64_t>(s.dims.count());
    auto need = checked_mul(s.voxel_bytes(), static_cast<std::uint64_t>(p.pool_steps) + 1);
    const auto bricks = checked_mul(voxels, 12 * static_cast<std::uint64_t>(p.allowed_L.back()));
    if (need && bricks) need = checked_add(*need, *bricks);
    const std::uint64_t memory = usable_memory_bytes();
    if (!need || *need > memory)
        throw tvvr::error(s.steps[0].source.string() + ": steps of " + std::to_string(s.voxel_bytes()) +
                          " bytes need about " + (need ? std::to_string(*need) : std::string("more than 2^64")) +
                          " bytes of memory with --readahead " + std::to_string(p.readahead) + " and -L " +
                          std::to_string(p.allowed_L.back()) + ", more than this machine's " + std::to_string(memory) +
                          " bytes; lower --readahead or -L");
    return *need;
}

// Every check of the value range, and the range itself: --range, an earlier plan's, the
// headers', or a scan. The scan keeps its read buffers for the run when the frames' steps take
// at most a quarter of the machine's memory: the run then reads nothing twice. Beyond that the
// series is read twice (the scan, then the run), and the summary says so.
resolved_range plan_range(const series& s, const options& o, run_plan& p) {
    if (o.known_range) {
        if (o.known_range->mode != o.range_scope)
            throw tvvr::error("--range: the range of an earlier plan of this run is per series, this one per step, or the reverse");
        return *o.known_range;
    }
    range_request rq;
    rq.option = o.range;
    rq.mode = o.range_scope;
    rq.skip_unreadable = o.skip_unreadable_steps;
    rq.io = o.io;
    rq.readahead = o.readahead;
    const bool every_step_has_one =
        std::all_of(s.steps.begin(), s.steps.end(), [](const step_file& f) { return f.header_range.has_value(); });
    const bool scans = !o.range && (o.range_scope == range_mode::per_step ? !every_step_has_one : !s.header_range);
    if (!scans || o.dist == distribution::direct) return resolve_range(s, rq);
    std::uint64_t kept_bytes = 0;
    for (int st : p.steps) {
        const std::uint64_t n = s.steps[static_cast<std::size_t>(st)].length;
        kept_bytes += (n + io::direct_alignment - 1) / io::direct_alignment * io::direct_alignment;
    }
    if (kept_bytes > usable_memory_bytes() / 4) return resolve_range(s, rq);
    // The read-ahead pool holds the whole run, plus room to read a step the scan could not.
    p.pool_steps = p.frames() + 2;
    p.memory_bytes = check_memory(s, p);
    p.frames_in_flight_bound = std::max(p.frames_in_flight_bound, p.frames());
    rq.keep = p.steps;
    p.kept = std::make_shared<kept_reads>();
    return resolve_range(s, rq, p.kept.get());
}

// The maps and opacity scales the camera path's keyframes set, loaded once here (a bad file
// fails before the first read). A relative "tf" is looked up beside the path's JSON first.
void load_path_tfs(run_plan& p, const options& o) {
    const auto dir = o.camera_path.parent_path();
    for (std::size_t k = 0; k < p.path.keys.size(); ++k) {
        const render::camera_keyframe& key = p.path.keys[k];
        if (key.opacity_scale) p.opacity_keys.emplace_back(key.at, *key.opacity_scale);
        if (!key.tf) continue;
        render::tf_request rq = o.transfer_function;
        rq.preset_or_path = *key.tf;
        rq.name.clear();
        rq.opacity_scale = 1.0;
        std::error_code ec;
        const std::filesystem::path beside = dir / *key.tf;
        if (std::filesystem::path(*key.tf).is_relative() && std::filesystem::is_regular_file(beside, ec))
            rq.preset_or_path = beside.string();
        try {
            p.tf_keys.push_back({key.at, *key.tf, render::load_transfer_function(rq, p.range.range)});
        } catch (const tvvr::error& e) {
            throw tvvr::error(o.camera_path.string() + ": keyframe " + std::to_string(k) + ": \"tf\": " + e.what());
        }
    }
}

}  // namespace

void check_options(const options& o, bool with_partitions) {
    (void)check_partition(o.processors, with_partitions ? o.partitions : 1);
    if (o.readahead < 0) throw tvvr::error("--readahead " + std::to_string(o.readahead) + ": must be 0 or more");
    // Below 1 kB/s a step of a few MB takes hours: a typo, not an emulated disk.
    if (!(o.io.bandwidth_mbps == 0 || (o.io.bandwidth_mbps >= 0.001 && std::isfinite(o.io.bandwidth_mbps))))
        throw tvvr::error("--io-bandwidth: must be 0 (unlimited) or a finite rate of at least 0.001 MB/s");
    if (!(o.render.step_voxels > 0 && o.render.step_voxels <= 64))
        throw tvvr::error("--step: the sample distance must be in (0, 64] voxels");
    if (!(o.render.ert > 0 && o.render.ert <= 1)) throw tvvr::error("--ert: the termination opacity must be in (0, 1]");
    if (o.range) check_range(*o.range, "--range");
    if (o.range && o.range_scope == range_mode::per_step) throw tvvr::error("--range: per-step or lo,hi, not both");
}

run_plan make_plan(const series& s, const options& o) {
    if (s.size() == 0) throw tvvr::error("the series has no steps");
    check_options(o, true);
    run_plan p;
    p.input = &s;
    p.part = runtime::partition(o.processors, o.partitions);
    const int gs = p.part.group_size();
    p.allowed_L = {o.partitions};
    for (int l : o.regroup_to) {
        (void)check_partition(o.processors, l);
        p.allowed_L.push_back(l);
    }
    std::sort(p.allowed_L.begin(), p.allowed_L.end());
    p.allowed_L.erase(std::unique(p.allowed_L.begin(), p.allowed_L.end()), p.allowed_L.end());
    const int L = p.allowed_L.back();  // the most groups: the sizes below are for the largest
    const int max_gs = o.processors / p.allowed_L.front();
    if (o.dist == distribution::direct && p.may_regroup())
        throw tvvr::error("--distribution direct: a bricked store serves one group size, so the run cannot regroup");
    p.pin = o.pin;
    p.readahead = o.readahead;
    p.io = o.io;

    p.steps = o.steps;
    if (p.steps.empty())
        for (int i = 0; i < s.size(); ++i) p.steps.push_back(i);
    for (int st : p.steps)
        if (st < 0 || st >= s.size()) throw tvvr::error("step " + std::to_string(st) + " is not in the series");

    p.dist = o.dist;
    if (o.dist == distribution::direct) {
        if (!s.bricked)
            throw tvvr::error(
                "--distribution direct needs a bricked store: make one with tvvr convert INPUT -o DIR --bricks " +
                std::to_string(gs));
        if (s.bricked->decomp.size() != gs)
            throw tvvr::error("--distribution direct: the store is bricked for " +
                              std::to_string(s.bricked->decomp.size()) + " nodes, but a group has " +
                              std::to_string(gs) + " (P/L); convert it with --bricks " + std::to_string(gs));
        p.decomp = s.bricked->decomp;
        p.decomps[gs] = p.decomp;
    } else {
        for (int l : p.allowed_L) p.decomps[o.processors / l] = decompose(s.dims, o.processors / l);
        p.decomp = p.decomps.at(gs);
    }
    p.sync = o.sync;
    for (int l : p.allowed_L) {
        const int g = o.processors / l;
        if (o.compositor == composite::strategy::binary_swap && (g & (g - 1)) != 0)
            throw tvvr::error("--compositor binary-swap needs a group size that is a power of two, not " +
                              std::to_string(g) + "; use direct-send or auto");
    }
    p.compositor = o.compositor;
    p.render = o.render;

    p.write_frames = o.write_frames;
    p.out_dir = o.out_dir;
    p.format = o.format;
    p.background = o.background;
    if (o.write_frames) check_output_dir(o.out_dir);
    p.skip_unreadable_steps = o.skip_unreadable_steps;
    p.catch_signals = o.catch_signals;

    p.window = o.sync == sync_mode::lockstep ? 1 : 2;
    p.data_capacity = o.dist == distribution::slices ? 16 : 1;
    p.peer_capacity = static_cast<std::size_t>(4 * max_gs);
    p.host_capacity = static_cast<std::size_t>(2 * o.processors + 2);
    // K steps read ahead, the one being distributed, the one the collector may still hold;
    // with direct, each group's nodes keep a read buffer until their init ends.
    p.pool_steps = o.readahead + 2 + (o.dist == distribution::direct ? L : 0);
    // K read ahead + 1 being distributed, and per group: the frames its nodes work on (window)
    // plus one waiting in their data inboxes, plus one waiting in the host's inbox to be written.
    p.frames_in_flight_bound = o.readahead + 1 + L * (p.window + 2);
    p.memory_bytes = check_memory(s, p);

    p.range = plan_range(s, o, p);
    if (p.range.mode == range_mode::per_step && o.transfer_function.placement == render::tf_placement::preset_range)
        throw tvvr::error("--range per-step cannot go with --tf-range preset: the colour map's data values would land "
                          "somewhere else in every frame; use --tf-range data");
    p.tf = render::load_transfer_function(o.transfer_function, p.range.range);
    p.camera = o.camera;
    if (!o.camera_path.empty()) {
        if (o.camera.orbit_deg_per_frame != 0) throw tvvr::error("--orbit cannot go with --camera-path (give the azimuth in the path)");
        p.path = render::load_camera_path(o.camera_path.string());
        if (p.path.by_time) {
            std::vector<double> times;
            for (int i = 0; i < s.size(); ++i) {
                const auto t = s.time_of(i);
                if (!t) {
                    times.clear();
                    break;
                }
                if (!times.empty() && *t < times.back())
                    throw tvvr::error(o.camera_path.string() + ": keyframes at \"time\" need the series' times in order, but step " +
                                      std::to_string(i) + "'s comes before step " + std::to_string(i - 1) + "'s");
                times.push_back(*t);
            }
            p.path = render::place_on_steps(p.path, times, o.camera_path.string());
        }
        load_path_tfs(p, o);
    } else if (o.camera.orbit_deg_per_frame != 0) {
        p.path = render::orbit_path(o.camera, o.camera.orbit_deg_per_frame, s.size() - 1);
    }
    // Bad camera options (or a path that leaves the valid range) fail here, not on a node.
    (void)render::make_camera(o.camera, s.dims, s.spacing, 0);
    for (int f = 0; f < p.frames(); ++f) (void)p.camera_for(f);

    p.annotations = o.annotations;
    p.variable = o.variable.empty() ? s.variable : o.variable;  // the legend's caption: --var, or the reader's choice
    if (!o.movie.empty()) {
        if (!o.write_frames) throw tvvr::error("--movie " + o.movie.string() + ": cannot go with --no-output");
        output::check_movie_path(o.movie);
    }
    p.movie = o.movie;
    if (o.movie_settings.fps < 1 || o.movie_settings.fps > 240)
        throw tvvr::error("--fps " + std::to_string(o.movie_settings.fps) + ": expected 1 to 240");
    if (o.movie_settings.crf < -1 || o.movie_settings.crf > 63)
        throw tvvr::error("--crf " + std::to_string(o.movie_settings.crf) + ": expected 0 to 51 (H.264) or 0 to 63 (VP9)");
    p.movie_settings = o.movie_settings;
    if (o.format == frame_format::none && o.movie.empty() && o.write_frames)
        throw tvvr::error("--format none writes no frames: give --movie FILE, or --no-output to render without writing");
    return p;
}

camera_params run_plan::params_for(int frame) const {
    camera_params c = camera;
    if (!path.empty()) {
        c = render::camera_at(path, camera, step_of(frame));
        c.orbit_deg_per_frame = 0;  // the path holds the orbit
    }
    if (!c.focus)  // the volume's centre, computed as make_camera computes it (bit for bit)
        c.focus = std::array<double, 3>{0.5 * (static_cast<double>(input->dims.x - 1) * input->spacing[0]),
                                        0.5 * (static_cast<double>(input->dims.y - 1) * input->spacing[1]),
                                        0.5 * (static_cast<double>(input->dims.z - 1) * input->spacing[2])};
    return c;
}

render::transfer_function run_plan::tf_of(int frame) const {
    if (tf_keys.empty() && opacity_keys.empty()) return tf;
    const double at = step_of(frame);
    double scale = tf.opacity_scale;
    if (!opacity_keys.empty()) {
        if (at <= opacity_keys.front().first) {
            scale = opacity_keys.front().second;
        } else if (at >= opacity_keys.back().first) {
            scale = opacity_keys.back().second;
        } else {
            const auto it = std::upper_bound(opacity_keys.begin(), opacity_keys.end(), at,
                                             [](double v, const std::pair<double, double>& k) { return v < k.first; });
            const auto& [a0, s0] = *(it - 1);
            const auto& [a1, s1] = *it;
            scale = s0 + (at - a0) / (a1 - a0) * (s1 - s0);
        }
    }
    render::transfer_function out = tf;
    if (!tf_keys.empty()) {
        if (at <= tf_keys.front().at) {
            out = tf_keys.front().tf;
        } else if (at >= tf_keys.back().at) {
            out = tf_keys.back().tf;
        } else {
            const auto it = std::upper_bound(tf_keys.begin(), tf_keys.end(), at, [](double v, const tf_key& k) { return v < k.at; });
            const tf_key& a = *(it - 1);
            const tf_key& b = *it;
            const double w = (at - a.at) / (b.at - a.at);
            if (a.what == b.what || w == 0.0) out = a.tf;  // the same map on both sides: nothing to blend
            else return render::blend(a.tf, b.tf, w, scale);
        }
    }
    out.opacity_scale = scale;
    return out;
}

render::camera run_plan::camera_for(int frame) const {
    return render::make_camera(params_for(frame), input->dims, input->spacing, step_of(frame));
}

int run_plan::peer_messages_per_frame(int gs, int rank) const {
    if (gs == 1) return 0;
    // The number of receives of a rank does not depend on the view (only the order of blending
    // does), so any order gives it.
    std::vector<int> order(static_cast<std::size_t>(gs));
    for (int i = 0; i < gs; ++i) order[static_cast<std::size_t>(i)] = i;
    const composite::schedule s = composite::make_schedule(compositor, order, 64);
    int n = 0;
    for (const auto& round : s.ranks[static_cast<std::size_t>(rank)].rounds)
        n += static_cast<int>(round.receives.size());
    if (sync == sync_mode::lockstep) n += 3 * (gs - 1);
    return n;
}

}  // namespace tvvr::pipeline
