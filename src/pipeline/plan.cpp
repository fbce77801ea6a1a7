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

    p.range = resolve_range(s, o.range, o.skip_unreadable_steps);
    p.tf = render::load_transfer_function(o.transfer_function, p.range.range);
    p.camera = o.camera;
    if (!o.camera_path.empty()) {
        if (o.camera.orbit_deg_per_frame != 0) throw tvvr::error("--orbit cannot go with --camera-path (give the azimuth in the path)");
        p.path = render::load_camera_path(o.camera_path.string());
        if (p.path.by_time)
            throw tvvr::error(o.camera_path.string() +
                              ": keyframes at \"time\" need a series with physical times; this one has none (use \"frame\")");
    } else if (o.camera.orbit_deg_per_frame != 0) {
        p.path = render::orbit_path(o.camera, o.camera.orbit_deg_per_frame, s.size() - 1);
    }
    // Bad camera options (or a path that leaves the valid range) fail here, not on a node.
    (void)render::make_camera(o.camera, s.dims, s.spacing, 0);
    for (int f = 0; f < p.frames(); ++f) (void)p.camera_for(f);

    p.annotations = o.annotations;
    p.variable = o.variable;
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
