// What a run needs in memory at most, and fitting it to the budget (plan_memory.hpp).
#include "pipeline/plan_memory.hpp"

#include <pthread.h>

#include <optional>
#include <string>

#include "common/checked.hpp"
#include "common/error.hpp"
#include "common/memory.hpp"

namespace tvvr::pipeline {
namespace {

// What a run holds at most, by kind (nullopt: more than 2^64):
//  - steps: the read-ahead pool's `pool_steps` whole steps and the step being decoded;
//  - bricks: 8 bytes a voxel of each brick's data box (the voxel words, ghost layer included,
//    which dominates when bricks are small), for the `window` frames a node works on, in every
//    group;
//  - images: 16 bytes a pixel per image: each node's partial images (window) and the pieces it
//    receives (about one image), the host's frames being assembled and waiting to be written
//    (per group window + 2), and the one being written;
//  - nodes: their threads, coroutine frames and mailboxes, node_overhead_bytes each; under an
//    address-space limit (ulimit -v) each thread's whole stack reservation instead;
//  - movie: the encoder's frames in flight (movie_encoder_bytes);
//  - held: what the process holds already when the plan is made (its resident set: libraries,
//    the series' headers) and what the caller holds beside the run (memory_settings::caller_bytes);
//  - allocator: what the heap keeps beyond the buffers alive (allocator_allowance_bytes).
struct memory_need {
    std::optional<std::uint64_t> steps, bricks, images, nodes, movie, held, total;
};

memory_need need_of(const series& s, const run_plan& p, std::uint64_t held) {
    // With -L auto the run may regroup: the most groups hold the most bricks and images.
    const int P = p.flow.part.processors(), L = p.flow.allowed_L.back();
    const std::uint64_t image = 16ull * static_cast<std::uint64_t>(p.view.camera.width) * static_cast<std::uint64_t>(p.view.camera.height);
    std::uint64_t group_voxels = 0;  // data boxes of all groups, at the L that has the most
    for (int l : p.flow.allowed_L) {
        const decomposition& d = p.decomp_for(P / l);
        std::uint64_t v = 0;
        for (int b = 0; b < d.size(); ++b) v += static_cast<std::uint64_t>(d.data_box(b).count());
        group_voxels = std::max(group_voxels, v * static_cast<std::uint64_t>(l));
    }
    std::uint64_t per_node = node_overhead_bytes;
    if (address_space_limited()) {
        pthread_attr_t attr;
        std::size_t stack = 8u << 20;
        if (pthread_getattr_default_np(&attr) == 0) {
            (void)pthread_attr_getstacksize(&attr, &stack);
            pthread_attr_destroy(&attr);
        }
        per_node += stack;
    }
    memory_need m;
    // The decoded copies of the steps held (two for a blending frame).
    m.steps = checked_mul(s.voxel_bytes(), static_cast<std::uint64_t>(p.io.pool_steps) + (p.blends ? 2 : 1));
    // A node keeps its parts of the steps its frames show while they show them: when a step
    // serves more than one frame, up to node_parts_held(window) of them, and a blend (one buffer).
    // (With bricks a node's parts are views of the read buffers, counted in the pool below.)
    const bool parts_stay = (p.blends || p.shared_steps) && p.flow.dist != distribution::bricks;
    const std::uint64_t per_voxel = 8ull * static_cast<std::uint64_t>(p.flow.window) +
                                    (parts_stay ? scalar_size(s.type) * static_cast<std::uint64_t>(node_parts_held(p.flow.window)) : 0ull) +
                                    (p.blends ? scalar_size(blend_type(s.type)) : 0ull);
    m.bricks = checked_mul(group_voxels, per_voxel);
    const std::uint64_t images_count = static_cast<std::uint64_t>(P) * static_cast<std::uint64_t>(p.flow.window + 1) +
                                       static_cast<std::uint64_t>(L) * static_cast<std::uint64_t>(p.flow.window + 2) + 1;
    m.images = checked_mul(image, images_count);
    m.nodes = checked_mul(per_node, static_cast<std::uint64_t>(P) + 1);
    m.movie = p.output.movie.empty() ? 0 : movie_encoder_bytes(p.view.camera.width, p.view.camera.height);
    m.held = held;
    std::optional<std::uint64_t> t = 0;
    for (const auto& part : {m.steps, m.bricks, m.images, m.nodes, m.movie, m.held,
                             std::optional<std::uint64_t>(allocator_allowance_bytes)})
        t = t && part ? checked_add(*t, *part) : std::nullopt;
    m.total = t;
    return m;
}

std::string bytes_text(const std::optional<std::uint64_t>& v) { return v ? std::to_string(*v) : std::string("more than 2^64"); }

// "(steps N, bricks N, images N, nodes N, movie N, held N) with -P .. and --image WxH"
std::string need_text(const memory_need& m, const run_plan& p) {
    return "(steps " + bytes_text(m.steps) + ", bricks " + bytes_text(m.bricks) + ", images " + bytes_text(m.images) +
           ", nodes " + bytes_text(m.nodes) + ", movie " + bytes_text(m.movie) + ", already resident " + bytes_text(m.held) +
           ", allocator " + std::to_string(allocator_allowance_bytes) +
           ") with -P " + std::to_string(p.flow.part.processors()) + ", -L " + std::to_string(p.flow.allowed_L.back()) +
           ", --readahead " + std::to_string(p.io.readahead) + (p.flow.window == 1 ? ", one frame at a time a node" : "") + ", " + std::to_string(p.read_steps.size()) + " steps for " +
           std::to_string(p.frames()) + " frames and --image " + std::to_string(p.view.camera.width) + "x" +
           std::to_string(p.view.camera.height);
}

}  // namespace

// The read-ahead pool and the frames-in-flight bound, which follow K (p.io.readahead).
void size_read_ahead(run_plan& p) {
    const int L = p.flow.allowed_L.back();
    // K steps read ahead, the one being distributed, the one the collector may still hold;
    // with direct, each group's nodes keep a step's read buffers until their init ends, or while
    // their frames show it: up to 2 (window + 1) steps a group (node_parts_held). With bricks
    // they keep views of them likewise; only while frames show them does that need room (a node
    // lets go of a view it holds for one frame after its init, which waits on no read: the
    // reader waits for it at worst). A blending frame holds its two steps at once: one more.
    const bool serves_frames = p.shared_steps || p.blends;
    p.io.pool_steps = p.io.readahead + 2 + (p.blends ? 1 : 0) +
                      (p.flow.dist == distribution::direct ? L * (serves_frames ? node_parts_held(p.flow.window) : 1)
                       : p.flow.dist == distribution::bricks && serves_frames ? L * node_parts_held(p.flow.window)
                                                                               : 0);
    // K read ahead + 1 being distributed, and per group: the frames its nodes work on (window)
    // plus one waiting in their data inboxes, plus one waiting in the host's inbox to be written.
    p.flow.frames_in_flight_bound = p.io.readahead + 1 + L * (p.flow.window + 2);
}

// Refuse before anything is allocated, and fit the memory budget: the run's need (need_of)
// with the K asked for, else with K lowered one by one (read-ahead shrinks first: it only
// hides reads). Where even K = 0 does not fit and the nodes work on two frames at once
// (dataflow), they work on one (each node's bricks are half as many: the next frame's init
// waits for this one's ray cast), with K again as asked and lowered as far as needed. Else the
// run is refused with one line naming the least it needs (at K = 0, one frame a node).
void fit_memory(const series& s, const options& o, run_plan& p) {
    const std::uint64_t usable = usable_memory_bytes();
    if (o.memory.budget && *o.memory.budget > usable)
        throw tvvr::error("--memory-budget " + std::to_string(*o.memory.budget) + ": more than this machine's " +
                          std::to_string(usable) + " bytes of usable memory (physical, or the cgroup's or ulimit -v's limit)");
    p.memory_budget = o.memory.budget.value_or(default_memory_budget(usable));
    p.budget_given = o.memory.budget.has_value();
    const auto resident = resident_bytes();
    const std::optional<std::uint64_t> held = checked_add(resident, o.memory.caller_bytes);
    const int asked_K = p.io.readahead;
    for (;;) {
        const memory_need m = need_of(s, p, held.value_or(UINT64_MAX));
        if (held && m.total && *m.total <= p.memory_budget) {
            p.memory_bytes = *m.total;
            return;
        }
        if (p.io.readahead > 0 && held) {
            --p.io.readahead;
            size_read_ahead(p);
            continue;
        }
        if (p.flow.window > 1 && held) {
            p.flow.window = 1;
            p.io.readahead = asked_K;
            size_read_ahead(p);
            continue;
        }
        if (p.budget_given)
            throw tvvr::error("--memory-budget " + std::to_string(p.memory_budget) + ": below what the run needs at least, " +
                              bytes_text(m.total) + " bytes " + need_text(m, p) +
                              "; give at least that, or lower -P, --image or -L");
        throw tvvr::error(s.steps[0].source.string() + ": the run needs about " + bytes_text(m.total) +
                          " bytes of memory " + need_text(m, p) + ", more than this machine's memory budget of " +
                          std::to_string(p.memory_budget) + " bytes (half of its " + std::to_string(usable) +
                          " usable; --memory-budget sets it); lower -P, --image or -L");
    }
}


}  // namespace tvvr::pipeline
