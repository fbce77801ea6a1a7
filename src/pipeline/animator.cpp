// animate(): checks the options, builds the run's plan and mailboxes, starts the machine with the
// host and node coroutines, and gathers what they measured.
#include "pipeline/animator.hpp"

#include <unistd.h>

#include <algorithm>
#include <csignal>

#include <asio/signal_set.hpp>

#include "common/checked.hpp"
#include "common/error.hpp"
#include "common/memory.hpp"
#include "composite/schedule.hpp"
#include "pipeline/flow.hpp"

namespace tvvr::pipeline {

const char* distribution_name(distribution d) {
    switch (d) {
        case distribution::slices: return "slices";
        case distribution::bricks: return "bricks";
        case distribution::direct: return "direct";
    }
    return "?";
}
const char* sync_name(sync_mode s) { return s == sync_mode::lockstep ? "lockstep" : "dataflow"; }

render::camera run_plan::camera_for(int frame) const {
    return render::make_camera(opt.camera, input->dims, input->spacing, steps[static_cast<std::size_t>(frame)]);
}

int run_plan::peer_messages_per_frame(int rank) const {
    const int gs = part.group_size();
    if (gs == 1) return 0;
    // The number of receives of a rank does not depend on the view (only the order of blending
    // does), so any order gives it.
    std::vector<int> order(static_cast<std::size_t>(gs));
    for (int i = 0; i < gs; ++i) order[static_cast<std::size_t>(i)] = i;
    const composite::schedule s = composite::make_schedule(opt.compositor, order, 64);
    int n = 0;
    for (const auto& round : s.ranks[static_cast<std::size_t>(rank)].rounds) n += static_cast<int>(round.receives.size());
    if (opt.sync == sync_mode::lockstep) n += 3 * (gs - 1);
    return n;
}

std::vector<int> run_plan::frames_of_group(int group) const {
    std::vector<int> out;
    for (int f = group; f < static_cast<int>(steps.size()); f += part.groups()) out.push_back(f);
    return out;
}

void mailboxes::close_all() {
    for (auto& b : data) b->close();
    for (auto& b : peer) b->close();
    host->close();
}

result animate(const series& s, const options& o) {
    result r = run_animation(s, o);
    if (r.error) std::rethrow_exception(r.error);
    return r;
}

result run_animation(const series& s, const options& o) {
    if (s.size() == 0) throw tvvr::error("the series has no steps");
    run_plan plan;
    plan.input = &s;
    plan.opt = o;
    plan.part = runtime::partition(o.processors, o.partitions);
    const int gs = plan.part.group_size();
    if (o.readahead < 0) throw tvvr::error("--readahead " + std::to_string(o.readahead) + ": must be 0 or more");
    plan.steps = o.steps;
    if (plan.steps.empty())
        for (int i = 0; i < s.size(); ++i) plan.steps.push_back(i);
    for (int st : plan.steps)
        if (st < 0 || st >= s.size()) throw tvvr::error("step " + std::to_string(st) + " is not in the series");
    if (o.dist == distribution::direct) {
        if (!s.bricked)
            throw tvvr::error("--distribution direct needs a bricked store: make one with tvvr convert INPUT -o DIR --bricks " +
                              std::to_string(gs));
        if (s.bricked->decomp.size() != gs)
            throw tvvr::error("--distribution direct: the store is bricked for " + std::to_string(s.bricked->decomp.size()) +
                              " nodes, but a group has " + std::to_string(gs) + " (P/L); convert it with --bricks " +
                              std::to_string(gs));
        plan.decomp = s.bricked->decomp;
    } else {
        plan.decomp = decompose(s.dims, gs);
    }
    if (o.compositor == composite::strategy::binary_swap && (gs & (gs - 1)) != 0)
        throw tvvr::error("--compositor binary-swap needs a group size that is a power of two, not " + std::to_string(gs) +
                          "; use direct-send or auto");
    if (o.write_frames) {
        std::error_code ec;
        std::filesystem::create_directories(o.out_dir, ec);
        if (ec) throw tvvr::error(o.out_dir.string() + ": cannot create the output directory: " + ec.message());
        if (::access(o.out_dir.c_str(), W_OK) != 0)
            throw tvvr::error(o.out_dir.string() + ": the output directory is not writable");
    }
    {
        // Refuse before anything is allocated: the read-ahead pool holds `pool` whole steps, and
        // each group's bricks hold about 12 bytes a voxel after init (values and gradients).
        const std::uint64_t pool_steps = static_cast<std::uint64_t>(o.readahead) + 2 +
                                         (o.dist == distribution::direct ? static_cast<std::uint64_t>(plan.part.groups()) : 0);
        const std::uint64_t voxels = static_cast<std::uint64_t>(s.dims.count());
        auto need = checked_mul(s.voxel_bytes(), pool_steps + 1);
        const auto bricks = checked_mul(voxels, 12 * static_cast<std::uint64_t>(plan.part.groups()));
        if (need && bricks) need = checked_add(*need, *bricks);
        const std::uint64_t memory = usable_memory_bytes();
        if (!need || *need > memory)
            throw tvvr::error(s.steps[0].source.string() + ": steps of " + std::to_string(s.voxel_bytes()) +
                              " bytes need about " + (need ? std::to_string(*need) : std::string("more than 2^64")) +
                              " bytes of memory with --readahead " + std::to_string(o.readahead) + " and -L " +
                              std::to_string(plan.part.groups()) + ", more than this machine's " + std::to_string(memory) +
                              " bytes; lower --readahead or -L");
    }
    result res;
    // A scan of every step for the range is part of the wait for the first frame: the run's
    // clock starts before it (start-up latency includes it).
    const auto range_start = std::chrono::steady_clock::now();
    res.range = resolve_range(s, o.range);
    plan.range = res.range.range;
    plan.tf = render::load_transfer_function(o.transfer_function, plan.range);
    (void)render::make_camera(o.camera, s.dims, s.spacing, 0);  // bad camera options fail here, not on a node
    plan.window = o.sync == sync_mode::lockstep ? 1 : 2;
    plan.data_capacity = o.dist == distribution::slices ? 16 : 1;

    runtime::machine m({.nodes = o.processors, .pin = o.pin});
    mailboxes boxes;
    for (int i = 0; i < o.processors; ++i) {
        boxes.data.push_back(std::make_unique<runtime::mailbox<data_msg>>(plan.data_capacity));
        // A step's pieces from every peer fit, so a fast peer never waits on a slow receiver's router.
        boxes.peer.push_back(std::make_unique<runtime::mailbox<peer_msg>>(static_cast<std::size_t>(4 * gs)));
    }
    boxes.host = std::make_unique<runtime::mailbox<host_msg>>(static_cast<std::size_t>(2 * o.processors + 2));

    // The I/O manager and its read-ahead belong to the host's loop; they are built here, before
    // the host's thread starts, so a stop hook can reach them.
    io::io_manager io(m.host_context(), o.io);
    const int pool = o.readahead + 2 + (o.dist == distribution::direct ? plan.part.groups() : 0);
    io::read_ahead ra(io, read_plan(plan), {.depth = o.readahead, .pool_steps = pool});
    m.on_stop([&] {
        boxes.close_all();
        asio::post(m.host_context(), [&ra] { ra.cancel(); });
    });

    std::optional<asio::signal_set> signals;
    int caught = 0;
    if (o.catch_signals) {
        signals.emplace(m.host_context(), SIGINT, SIGTERM);
        signals->async_wait([&](const asio::error_code& ec, int sig) {
            if (ec) return;
            caught = sig;
            m.request_stop();
            // A second signal ends the process at once, as a user pressing Ctrl-C twice expects.
            std::signal(SIGINT, SIG_DFL);
            std::signal(SIGTERM, SIG_DFL);
        });
    }

    host_totals totals;
    plan.t0 = res.range.source == range_source::scan ? range_start : std::chrono::steady_clock::now();
    try {
        m.run([&]() -> asio::awaitable<void> { co_await host_main(m, plan, boxes, ra, totals); },
              [&](int node) -> asio::awaitable<void> { co_await node_main(m, plan, boxes, node); });
    } catch (const runtime::run_error&) {
        res.error = std::current_exception();  // every thread is joined: totals are safe to read
    }

    res.backend = io.backend();
    res.placement_note = m.placement_note();
    res.pinned = m.distinct_cores();
    res.max_frames_in_flight = totals.max_in_flight;
    // K read ahead + 1 being distributed, and per group: the steps its nodes work on (window)
    // plus one waiting in their data inboxes, plus one waiting in the host's inbox to be written.
    res.frames_in_flight_bound = o.readahead + 1 + plan.part.groups() * (plan.window + 2);
    res.composite_bytes = totals.composite_bytes;
    res.signal = caught;
    res.skipped = std::move(totals.skipped);
    res.log.frames = std::move(totals.frames);
    std::sort(res.log.frames.begin(), res.log.frames.end(), [](const auto& a, const auto& b) { return a.step < b.step; });
    res.log.nodes = std::move(totals.nodes);
    std::sort(res.log.nodes.begin(), res.log.nodes.end(), [](const auto& a, const auto& b) { return a.node < b.node; });
    // The host's I/O is its reads; distribution (cutting bricks, copying slices) overlaps
    // them in time, so adding the two would count some moments twice.
    res.log.host_io_busy = io.busy_time().count();
    res.log.frames_written = o.write_frames;
    return res;
}

}  // namespace tvvr::pipeline
