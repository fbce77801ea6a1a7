// Discrete-event simulator of the pipeline: a serial disk, a serial host distributor,
// L groups and K read-ahead buffers, for any machine size.
#pragma once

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

}  // namespace tvvr::model
