// Discrete-event simulator of the pipeline: a serial disk, a serial host distributor,
// L groups and K read-ahead buffers, for any machine size.
#pragma once

#include <vector>

#include "metrics/metrics.hpp"
#include "model/equations.hpp"

namespace tvvr::model {

// Simulates N steps on L groups, each step costing c (the costs of group size P / L), with
// K read-ahead buffers. The resources, all serving steps in step order:
//   disk:        reads one step at a time, t_read each;
//   buffers:     K host buffers; reading step s needs the buffer that step s - K left when
//                its distribution ended;
//   distributor: the host distributes one step at a time, t_io - t_read each;
//   group s mod L: takes step s once its previous step has appeared, is busy t_or - t_read.
// K = 0 is the paper's machine: no buffer, so a read starts only when the host and the
// group are both free, and read and distribution run back to back (t_io), the group busy
// t_or from read start; an unknown (NaN) t_read is taken as all of t_io there. Throws
// tvvr::error for N < 1, L < 1, K < 0, or K >= 1 with t_read unknown.
//
// Returns the event log the pipeline would have written: read_start, read_end, distributed
// and assembled = written = appears per step (the stage ends in between are NaN; there are
// no node records), and host_io_busy = N t_io. metrics::derive gives its figures.
metrics::run_log simulate(const step_cost& c, int N, int L, int K);

// tvvr's own pipeline, which differs from the paper's machine in one place: a group need not
// be free to be handed its next step. Each group's nodes have an inbox of `queue` steps, so
// the host's distribution of step s completes once the group has *started* step s - queue L
// (taken it out of its inbox), not once step s - L has appeared; reading and distributing the
// next step overlap the render even with K = 0 (docs/model.md, "tvvr's pipeline").
// Resources, in step order:
//   disk:        t_read per step; step s may start once the host has asked for step s - K
//                (finished distributing step s - K - 1), as io::read_ahead does;
//   host:        distributes step s (t_io - t_read) after its read and after step s - 1,
//                finishing no earlier than the admission of its group's inbox;
//   group s mod L: starts step s when distributed and when its previous step has appeared,
//                busy t_or - t_io (init, ray cast, composite, deliver).
// queue = 0 admits a step only when the group's previous step has appeared (an inbox of
// nothing). An unknown t_read is taken as all of t_io. Throws tvvr::error for N < 1, L < 1,
// K < 0 or queue < 0. Returns the same log as simulate(), except that `distributed` is when
// the group took the step (as the pipeline logs it), which is later than the host's send when
// the step waited in the inbox.
metrics::run_log simulate_queued(const step_cost& c, int N, int L, int K, int queue);

// A run whose frames are not its steps (docs/pipeline.md, "The timeline"): N_steps reads and
// N_frames renders. reads[f] is how many steps frame f reads first (0: its steps were read for an
// earlier frame; 1; 2 for a blend whose both steps are new); the sum is N_steps, the size N_frames.
// `steps` steps shown by `frames` frames spread evenly over their time (0: one frame per step,
// every entry 1), `linear` blending the two steps around a frame between them (else the nearer
// one), as pipeline::make_timeline places them. Throws tvvr::error for steps < 1 or frames < 0.
std::vector<int> timeline_reads(int steps, int frames, bool linear);

// simulate() and simulate_queued() for such a run: the disk reads reads[f] steps for frame f, back
// to back (none for a frame whose steps are held), with the read-ahead counted in steps (step j
// may be read once the host has asked for step j - K); the host distributes every frame
// (t_io - t_read, cut from the steps it holds) and every frame's group renders it. With every
// entry 1 they are the functions above. host_io_busy = N_steps t_read + N_frames (t_io - t_read).
metrics::run_log simulate(const step_cost& c, const std::vector<int>& reads, int L, int K);
metrics::run_log simulate_queued(const step_cost& c, const std::vector<int>& reads, int L, int K, int queue);

}  // namespace tvvr::model
