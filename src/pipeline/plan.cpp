// make_plan(): every check of a run's options and every size derived from them, in one place.
#include "pipeline/plan.hpp"
#include "pipeline/plan_memory.hpp"

#include <pthread.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <optional>
#include <cstdio>
#include <string>
#include <system_error>

#include "common/checked.hpp"
#include "common/divisors.hpp"
#include "common/error.hpp"
#include "common/format_number.hpp"
#include "common/memory.hpp"
#include "common/write_file.hpp"
#include "metrics/csv.hpp"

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

// Work per frame has a limit, so that a typo cannot make a run that never ends: the samples
// of one ray (the volume's diagonal over --step) and the samples of a frame (that times the
// pixels).
void check_work(const series& s, const render::view_settings& v) {
    const double diag = std::sqrt(static_cast<double>(s.dims.x) * static_cast<double>(s.dims.x) +
                                  static_cast<double>(s.dims.y) * static_cast<double>(s.dims.y) +
                                  static_cast<double>(s.dims.z) * static_cast<double>(s.dims.z));
    const double per_ray = diag / v.render.step_voxels;
    char text[256];
    if (per_ray > max_samples_per_ray) {
        std::snprintf(text, sizeof text,
                      "--step %g: %.3g samples per ray through this %lldx%lldx%lld volume, more than the limit of %.0e; "
                      "use --step %.3g or more",
                      v.render.step_voxels, per_ray, static_cast<long long>(s.dims.x), static_cast<long long>(s.dims.y),
                      static_cast<long long>(s.dims.z), max_samples_per_ray, diag / max_samples_per_ray);
        throw tvvr::error(text);
    }
    const double per_frame = per_ray * static_cast<double>(v.camera.width) * static_cast<double>(v.camera.height);
    if (per_frame > max_samples_per_frame) {
        std::snprintf(text, sizeof text,
                      "--image %dx%d with --step %g: %.3g samples per frame, more than the limit of %.0e; lower --image "
                      "or raise --step",
                      v.camera.width, v.camera.height, v.render.step_voxels, per_frame, max_samples_per_frame);
        throw tvvr::error(text);
    }
}

// Every check of the value range, and the range itself: --range, an earlier plan's, the
// headers', or a scan. The scan keeps its read buffers for the run when the frames' steps take
// at most a quarter of the machine's memory: the run then reads nothing twice. Beyond that the
// series is read twice (the scan, then the run), and the summary says so.
resolved_range plan_range(const series& s, const options& o, run_plan& p) {
    if (o.known_range) {
        if (o.known_range->mode != o.view.range_scope)
            throw tvvr::error("--range: the range of an earlier plan of this run is per series, this one per step, or the reverse");
        return *o.known_range;
    }
    range_request rq;
    rq.option = o.view.range;
    rq.mode = o.view.range_scope;
    rq.skip_unreadable = o.io.skip_unreadable_steps;
    rq.io = o.io;
    rq.readahead = o.io.readahead;
    rq.cache_dir = o.memory.range_cache;
    const bool every_step_has_one =
        std::all_of(s.steps.begin(), s.steps.end(), [](const step_file& f) { return f.header_range.has_value(); });
    const bool scans = !o.view.range && (o.view.range_scope == range_mode::per_step ? !every_step_has_one : !s.header_range);
    if (!scans || o.flow.dist == distribution::direct) return resolve_range(s, rq);
    // The scan streams through the run's read-ahead pool: it keeps the first steps the run
    // reads, as many as the pool holds beside the two buffers that cycle through the rest (K, one
    // more when frames blend), and hands the pool on; so it holds no more than the run's
    // read-ahead will, whatever the series' length, and the run reads the other steps again.
    const std::size_t keep = std::min(p.read_steps.size(), static_cast<std::size_t>(std::max(0, p.io.pool_steps - 2)));
    rq.pool_steps = p.io.pool_steps;
    rq.keep.assign(p.read_steps.begin(), p.read_steps.begin() + static_cast<std::ptrdiff_t>(keep));
    p.io.kept = std::make_shared<kept_reads>();
    return resolve_range(s, rq, p.io.kept.get());
}

// The maps and opacity scales the camera path's keyframes set, loaded once here (a bad file
// fails before the first read). A relative "tf" is looked up beside the path's JSON first.
void load_path_tfs(view_plan& v, const value_range& range) {
    for (std::size_t k = 0; k < v.path.keys.size(); ++k) {
        const render::camera_keyframe& key = v.path.keys[k];
        if (key.opacity_scale) v.opacity_keys.emplace_back(key.at, *key.opacity_scale);
        if (!key.tf) continue;
        render::tf_request rq = v.transfer_function;
        rq.preset_or_path = render::keyframe_tf_source(v.camera_path, *key.tf);
        rq.name.clear();
        rq.opacity_scale = 1.0;
        try {
            v.tf_keys.push_back({key.at, *key.tf, render::load_transfer_function(rq, range)});
        } catch (const tvvr::error& e) {
            throw tvvr::error(v.camera_path.string() + ": keyframe " + std::to_string(k) + ": \"tf\": " + e.what());
        }
    }
}

// The directory `d` names, "frames/" and "frames" alike.
std::filesystem::path dir_of(const std::filesystem::path& d) {
    std::filesystem::path c = std::filesystem::weakly_canonical(d).lexically_normal();
    return c.has_filename() ? c : c.parent_path();
}

// A file written after the run (the movie, the contact sheet) can be created: its directory
// exists and takes a file, unless it is the output directory, made last (a file in a missing
// directory failed after every frame).
void check_beside_output(const std::filesystem::path& file, const std::filesystem::path& out_dir, const std::string& label) {
    if (dir_of(file.has_parent_path() ? file.parent_path() : std::filesystem::path(".")) != dir_of(out_dir))
        check_can_create(file, label);
}

// --metrics and --summary can be written: checked before the output directory is made, so a
// missing directory fails now, not after every frame.
void check_csv_output(const std::filesystem::path& p, const char* option, const std::vector<std::string>* summary_header) {
    if (p.empty()) return;
    const std::string file = p.string();
    std::error_code ec;
    const std::filesystem::path dir = p.has_parent_path() ? p.parent_path() : std::filesystem::path(".");
    if (!std::filesystem::is_directory(dir, ec))
        throw tvvr::error(std::string(option) + " " + file + ": the directory " + dir.string() + " does not exist");
    if (::access(dir.c_str(), W_OK) != 0)
        throw tvvr::error(std::string(option) + " " + file + ": the directory " + dir.string() + " is not writable");
    const bool exists = std::filesystem::exists(p, ec);
    if (exists) {
        if (!std::filesystem::is_regular_file(p, ec)) throw tvvr::error(std::string(option) + " " + file + ": not a regular file");
        if (::access(p.c_str(), W_OK) != 0) throw tvvr::error(std::string(option) + " " + file + ": not writable");
        if (summary_header) (void)metrics::check_summary_header(p, *summary_header);
    }
    // A file written whole (the metrics; a new summary) goes through a temporary beside it: try
    // to create one now (under /proc, on a read-only mount, the create failed after every frame).
    if (!summary_header || !exists || std::filesystem::file_size(p, ec) == 0) check_can_create(p, std::string(option) + " " + file);
}

// The outputs besides the frames can be written: the movie, the contact sheet, the CSV files.
void check_output_files(const output::settings& out) {
    if (!out.movie.empty()) check_beside_output(out.movie, out.out_dir, out.movie.string());
    check_csv_output(out.metrics_csv, "--metrics", nullptr);
    if (!out.contact_sheet.empty())
        check_beside_output(out.contact_sheet, out.out_dir, "--contact-sheet " + out.contact_sheet.string());
    const std::vector<std::string> header = summary_columns();
    check_csv_output(out.summary_csv, "--summary", &header);
}

}  // namespace

int max_processors() {
    const long cores = sysconf(_SC_NPROCESSORS_ONLN);
    return static_cast<int>(std::max<long>(64, 16 * std::max<long>(1, cores)));
}

std::vector<std::string> summary_columns() {
    std::vector<std::string> v(std::begin(summary_option_columns), std::end(summary_option_columns));
    for (auto& c : metrics::summary_derived_columns()) v.push_back(std::move(c));
    return v;
}

void check_options(const options& o) {
    const flow_settings& f = o.flow;
    (void)check_partition(f.processors, f.auto_partitions() ? 1 : f.partitions);
    if (f.processors > max_processors())
        throw tvvr::error("-P " + std::to_string(f.processors) + ": at most " + std::to_string(max_processors()) +
                          " nodes on this machine's " + std::to_string(sysconf(_SC_NPROCESSORS_ONLN)) +
                          " cores (16 a core, at least 64): beyond that a run is all switching between threads and "
                          "messages between them");
    for (int l : f.regroup_to) (void)check_partition(f.processors, l);
    io::check(o.io);
    render::check(o.view);
    if (o.view.range) check_range(*o.view.range, "--range");
    output::check(o.output);
}

run_plan make_plan(const series& s, const options& o) {
    check_options(o);
    if (s.size() == 0) throw tvvr::error("the series has no steps");
    run_plan p;
    p.input = &s;
    // Each part as asked, whole; what it implies is derived below.
    static_cast<flow_settings&>(p.flow) = o.flow;
    static_cast<io::settings&>(p.io) = o.io;
    static_cast<render::view_settings&>(p.view) = o.view;
    p.output = o.output;
    p.catch_signals = o.catch_signals;

    // The L a frame may take: the one asked and regroup_to's, or with -L auto every divisor of
    // P (with direct, the one the bricked store serves).
    flow_plan& f = p.flow;
    const int P = f.processors;
    if (f.auto_partitions()) {
        f.allowed_L = divisors(P);
        if (f.dist == distribution::direct && s.bricked) {
            const int store = s.bricked->decomp.size();
            if (store >= 1 && P % store == 0) f.allowed_L = {P / store};
        }
    } else {
        f.allowed_L = f.regroup_to;
        f.allowed_L.push_back(f.partitions);
    }
    std::sort(f.allowed_L.begin(), f.allowed_L.end());
    f.allowed_L.erase(std::unique(f.allowed_L.begin(), f.allowed_L.end()), f.allowed_L.end());
    // -L auto's first frame is the policy's; its calibration starts at the most groups.
    f.part = runtime::partition(P, f.auto_partitions() ? f.allowed_L.back() : f.partitions);
    const int gs = f.part.group_size();
    const int max_gs = P / f.allowed_L.front();
    // A pre-integrated segment's ends, half a step from its sample, are read from the ghost layer.
    const render::render_options& ro = o.view.render;
    if (ro.preintegrated && ro.step_voxels > 2 && max_gs > 1)
        throw tvvr::error("--sampling " + std::string(name_in(render::sampling_names, render::sampling_of(ro))) +
                          " with --step " + format_g(ro.step_voxels) + ": a frame split into " + std::to_string(max_gs) +
                          " bricks needs a step of at most 2 voxels (a segment reaches half a step past its sample; the ghost layer is one "
                          "voxel deep)");
    if (f.dist == distribution::direct && p.may_regroup())
        throw tvvr::error("--distribution direct: a bricked store serves one group size, so the run cannot regroup");
    p.io.readahead_asked = o.io.readahead;

    p.line = make_timeline(s, o.steps, o.frames, o.interpolation);
    if (o.only_frames.empty()) {
        p.points = p.line.frames;
    } else {
        for (int n : o.only_frames) {
            if (n < 0 || n >= p.line.size())
                throw tvvr::error("frame " + std::to_string(n) + " is not on the timeline (frames 0 to " +
                                  std::to_string(p.line.size() - 1) + ")");
            if (!p.points.empty() && n <= p.points.back().number)
                throw std::logic_error("options::only_frames must increase");
            p.points.push_back(p.line.frames[static_cast<std::size_t>(n)]);
        }
    }
    for (const frame_point& fp : p.points) {
        p.blends = p.blends || fp.blends();
        for (int k = 0; k < (fp.blends() ? 2 : 1); ++k) {
            const int st = k == 0 ? fp.step0 : fp.step1;
            if (!p.read_steps.empty() && st <= p.read_steps.back()) {  // the frames' steps increase
                p.shared_steps = true;  // an earlier frame showed it too
                continue;
            }
            p.read_steps.push_back(st);
        }
    }

    if (f.dist == distribution::direct) {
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
        for (int l : f.allowed_L) {
            const int g = P / l;
            try {
                p.decomps[g] = decompose(s.dims, g);
            } catch (const tvvr::error&) {
                throw tvvr::error("-P " + std::to_string(P) + " -L " + std::to_string(l) + ": a " +
                                  std::to_string(s.dims.x) + "x" + std::to_string(s.dims.y) + "x" +
                                  std::to_string(s.dims.z) + " volume is too small for groups of " + std::to_string(g) +
                                  " nodes (P/L; each node needs a brick of at least one voxel); lower -P or raise -L");
            }
        }
        p.decomp = p.decomps.at(gs);
    }
    for (int l : f.allowed_L) {
        const int g = P / l;
        if (f.compositor == composite::strategy::binary_swap && (g & (g - 1)) != 0)
            throw tvvr::error("--compositor binary-swap needs a group size that is a power of two, not " +
                              std::to_string(g) + "; use direct-send or auto");
    }
    check_work(s, o.view);

    f.window = f.sync == sync_mode::lockstep ? 1 : 2;
    f.data_capacity = f.dist == distribution::slices ? 16 : 1;
    f.peer_capacity = static_cast<std::size_t>(4 * max_gs);
    f.host_capacity = static_cast<std::size_t>(2 * P + 2);
    size_read_ahead(p);

    fit_memory(s, o, p);  // before the range scan reads the series; may lower K

    p.range = plan_range(s, o, p);
    view_plan& v = p.view;
    v.tf = render::load_transfer_function(v.transfer_function, p.range.range);
    const camera_params& cam = v.camera;
    if (!v.camera_path.empty()) {
        v.path = render::load_camera_path(v.camera_path.string());
        if (v.path.by_time) {
            std::vector<double> times;
            for (int i = 0; i < s.size(); ++i) {
                const auto t = s.time_of(i);
                if (!t) {
                    times.clear();
                    break;
                }
                if (!times.empty() && *t < times.back())
                    throw tvvr::error(v.camera_path.string() + ": keyframes at \"time\" need the series' times in order, but step " +
                                      std::to_string(i) + "'s comes before step " + std::to_string(i - 1) + "'s");
                times.push_back(*t);
            }
            v.path = render::place_on_steps(v.path, times, v.camera_path.string());
            v.path_on_steps = true;
        }
        load_path_tfs(v, p.range.range);
    } else if (cam.orbit_deg_per_frame != 0) {
        // The orbit turns by frame of the timeline (a still volume orbits too).
        const int last = std::max(1, p.line.size() - 1);
        const double end = cam.azimuth_deg + cam.orbit_deg_per_frame * last;
        if (!(std::abs(end) <= render::max_azimuth_deg))
            throw tvvr::error("--orbit " + format_g(cam.orbit_deg_per_frame) + ": the azimuth reaches " + format_g(end) +
                              " degrees at frame " + std::to_string(last) + ", beyond +-1e9 (the limit)");
        v.path = render::orbit_path(cam, cam.orbit_deg_per_frame, p.line.size() - 1);
    }
    // Bad camera options (or a path that leaves the valid range) fail here, not on a node.
    (void)render::make_placed_camera(cam, {s.dims, s.spacing, s.origin}, {s.dims, s.spacing, s.origin}, 0);
    // Every frame of the timeline, not only this plan's (--resume renders some): a path or
    // orbit that leaves the valid range late fails before the first frame of any run of it.
    for (const frame_point& fp : p.line.frames) {
        // A blend mixes two steps voxel by voxel: only where both lie on the same grid.
        if (fp.blends() && !(s.geometry_of(fp.step0) == s.geometry_of(fp.step1)))
            throw tvvr::error("frame " + std::to_string(fp.number) + " blends steps " + std::to_string(fp.step0) + " (" +
                              s.steps[static_cast<std::size_t>(fp.step0)].source.string() + ") and " + std::to_string(fp.step1) +
                              " (" + s.steps[static_cast<std::size_t>(fp.step1)].source.string() +
                              "), whose spacing or origin differ: voxels of two grids cannot be blended; use "
                              "--time-interpolation nearest");
        try {
            (void)p.camera_for(fp);
        } catch (const tvvr::error& e) {
            const std::string where = !v.camera_path.empty() ? v.camera_path.string()
                                      : cam.orbit_deg_per_frame != 0 ? "--orbit " + format_g(cam.orbit_deg_per_frame)
                                                                     : std::string("the camera");
            throw tvvr::error(where + ": at frame " + std::to_string(fp.number) + ": " + e.what());
        }
    }

    // The legend's caption: the one asked for, or ParaView's title of the series' array (--var or
    // the reader's choice) with its component and units; the time label's units and format.
    if (p.output.variable.empty())
        p.output.variable = output::legend_caption(s.variable, s.steps.front().components, s.steps.front().component, s.units,
                                                   s.format == "HDF5");
    {
        double largest = 0;
        bool times = s.size() > 0;
        for (int i = 0; i < s.size(); ++i) {
            const auto t = s.time_of(i);
            times = times && t.has_value();
            if (t) largest = std::max(largest, std::abs(*t));
        }
        const output::annotation_set& an = p.output.annotations;
        p.output.time_axis = output::make_time_axis(an.time_format, an.time_units, s.time_units, largest, times);
    }
    check_output_files(p.output);
    // Last, once every check passed: a refused run leaves no empty output directory behind.
    if (p.output.write_frames) check_output_dir(p.output.out_dir);
    return p;
}

value_range run_plan::range_of(const frame_point& p) const {
    if (range.mode != range_mode::per_step) return range.range;
    const value_range a = range.of_step(p.step0);
    if (!p.blends()) return a;
    const value_range b = range.of_step(p.step1);
    const double w = p.weight;
    return {a.lo + w * (b.lo - a.lo), a.hi + w * (b.hi - a.hi)};
}

double run_plan::path_position(const frame_point& p) const { return view.path_on_steps ? p.step_position() : p.number; }

camera_params run_plan::params_for(const frame_point& p) const {
    camera_params c = view.camera;
    if (!view.path.empty()) {
        c = render::camera_at(view.path, view.camera, path_position(p));
        c.orbit_deg_per_frame = 0;  // the path holds the orbit
    }
    if (!c.focus)  // the first step's world centre, computed as make_camera computes it (bit for bit)
        c.focus = std::array<double, 3>{input->origin[0] + 0.5 * (static_cast<double>(input->dims.x - 1) * input->spacing[0]),
                                        input->origin[1] + 0.5 * (static_cast<double>(input->dims.y - 1) * input->spacing[1]),
                                        input->origin[2] + 0.5 * (static_cast<double>(input->dims.z - 1) * input->spacing[2])};
    return c;
}

render::camera camera_of(const series& s, const camera_params& c, const frame_point& p) {
    const grid_geometry g = s.geometry_of(p.step0);
    return render::make_placed_camera(c, {s.dims, s.spacing, s.origin}, {s.dims, g.spacing, g.origin}, p.number);
}

render::transfer_function run_plan::tf_of(const frame_point& p) const {
    if (view.tf_keys.empty() && view.opacity_keys.empty()) return view.tf;
    const double at = path_position(p);
    double scale = view.tf.opacity_scale;
    if (!view.opacity_keys.empty()) {
        if (at <= view.opacity_keys.front().first) {
            scale = view.opacity_keys.front().second;
        } else if (at >= view.opacity_keys.back().first) {
            scale = view.opacity_keys.back().second;
        } else {
            const auto it = std::upper_bound(view.opacity_keys.begin(), view.opacity_keys.end(), at,
                                             [](double v, const std::pair<double, double>& k) { return v < k.first; });
            const auto& [a0, s0] = *(it - 1);
            const auto& [a1, s1] = *it;
            scale = s0 + (at - a0) / (a1 - a0) * (s1 - s0);
        }
    }
    render::transfer_function out = view.tf;
    if (!view.tf_keys.empty()) {
        if (at <= view.tf_keys.front().at) {
            out = view.tf_keys.front().tf;
        } else if (at >= view.tf_keys.back().at) {
            out = view.tf_keys.back().tf;
        } else {
            const auto it = std::upper_bound(view.tf_keys.begin(), view.tf_keys.end(), at, [](double v, const view_plan::tf_key& k) { return v < k.at; });
            const view_plan::tf_key& a = *(it - 1);
            const view_plan::tf_key& b = *it;
            const double w = (at - a.at) / (b.at - a.at);
            if (a.what == b.what || w == 0.0) out = a.tf;  // the same map on both sides: nothing to blend
            else return render::blend(a.tf, b.tf, w, scale);
        }
    }
    out.opacity_scale = scale;
    return out;
}

render::camera run_plan::camera_for(const frame_point& p) const {
    return camera_of(*input, params_for(p), p);
}

std::shared_ptr<const render::preint_table> preint_of(const run_plan& plan, const render::transfer_function& tf,
                                                     const frame_view* previous) {
    if (!plan.view.render.preintegrated) return nullptr;
    if (previous && previous->preint && previous->tf == tf) return previous->preint;
    return std::make_shared<const render::preint_table>(
        render::make_preint_table(tf, plan.view.render.step_voxels / 2, plan.view.render.preint_table_size));
}

std::shared_ptr<const frame_view> make_view(const run_plan& plan, int frame, const frame_view* previous) {
    auto v = std::make_shared<frame_view>();
    v->frame = frame;
    v->point = plan.point(frame);
    v->params = plan.params_for(v->point);
    v->camera = camera_of(*plan.input, v->params, v->point);
    v->tf = plan.tf_of(v->point);
    v->range = plan.range_of(v->point);
    v->preint = preint_of(plan, v->tf, previous);
    return v;
}

int run_plan::peer_messages_per_frame(int gs, int rank) const {
    if (gs == 1) return 0;
    // The number of receives of a rank does not depend on the view (only the order of blending
    // does), so any order gives it.
    std::vector<int> order(static_cast<std::size_t>(gs));
    for (int i = 0; i < gs; ++i) order[static_cast<std::size_t>(i)] = i;
    const composite::schedule s = composite::make_schedule(flow.compositor, order, 64);
    int n = 0;
    for (const auto& round : s.ranks[static_cast<std::size_t>(rank)].rounds)
        n += static_cast<int>(round.receives.size());
    if (flow.sync == sync_mode::lockstep) n += 3 * (gs - 1);
    return n;
}

}  // namespace tvvr::pipeline
