// Equations 4.1-4.3 of Chiueh and Ma, as corrected against their own timelines
// (docs/model.md), the exact form for any N, and its extension to read-ahead.
#pragma once

namespace tvvr::model {

// Costs of one time step for one group size p (the paper's symbols):
//   t_io  = t_io(p): read the volume from disk and distribute it to the p nodes; the host's
//           serial I/O is busy for all of it;
//   t_or  = t_or(p): the whole step on its group, t_io included (read, distribute, render,
//           composite, deliver), so t_or >= t_io;
//   t_read: the disk-read part of t_io (t_io - t_read is distribution). Only read-ahead
//           (K >= 1) needs it, because only there do reading and distributing separate.
struct step_cost {
    double t_io = 0;
    double t_or = 0;
    double t_read = 0;
};

// (4.1) intra-volume, L = 1:  T(1) = N * t_or(P).
double eq_4_1(int N, double t_or_P);

// (4.2) inter-volume, L = P, N = k P:
//   T(P) = k max{t_or(1), P t_io(1)} + min{t_or(1) - t_io(1), (P - 1) t_io(1)}.
// Printed with min{} as here; the paper's prose around it swaps the two cases, and the
// timeline of Fig. 2 supports min{} (docs/model.md).
double eq_4_2(int N, int P, double t_io_1, double t_or_1);

// (4.3) hybrid, L groups of P_g = P / L nodes, N = k L:
//   T(L) = N/L max{t_or(P_g), L t_io(P_g)} + min{t_or(P_g) - t_io(P_g), (L - 1) t_io(P_g)}.
// The paper prints max{} in the second term; that contradicts (4.1) at L = 1 and the
// timeline, so tvvr uses min{} (docs/model.md). Requires N to be a multiple of L.
double eq_4_3(int N, int L, double t_io, double t_or);

// The same timeline for any N >= 1 (N need not be a multiple of L), no read-ahead:
// step s starts at S_s = max(S_{s-1} + t_io, S_{s-L} + t_or) and appears at S_s + t_or, so
//   T = t_or + max{(N - 1) t_io, floor((N - 1) / L) t_or + ((N - 1) mod L) t_io}.
// Equals eq_4_3 when L divides N.
double overall_no_readahead(int N, int L, const step_cost& c);

// Overall time with read-ahead buffers that never run out (K large): the disk reads step
// after step back to back; the host distributes in step order; a group takes a step once its
// previous step has appeared. The longest path over where the chain leaves the disk:
//   T = t_g + max_{i=0..N-1} [ (i+1) t_read + max{ m t_d, floor(m/L) t_g + (m mod L) t_d } ],
//   m = N - 1 - i, t_d = t_io - t_read, t_g = t_or - t_read.
// A lower bound on the simulated time for any finite K >= 1, reached when K is large enough.
double overall_readahead_unbounded(int N, int L, const step_cost& c);

// tvvr's pipeline (simulate_queued with queue 1, K = 0) when distribution costs nothing beside
// the read (t_read = t_io): a group's inbox holds one step, so the host reads and sends step
// s + L while the group renders step s. With t_g = t_or - t_io, the group's own work,
//   T = max{ N t_io + t_g,  ((N - 1) mod L + 1) t_io + ceil(N / L) t_g }:
// I/O-bound (L t_io >= t_g) the host never waits and the last step ends t_g after the last read;
// CPU-bound every group renders back to back after its first read, and the group of the last
// step holds ceil(N / L) of them. At L = 1 CPU-bound it is t_io + N t_g where (4.1) gives N t_or.
double overall_inbox(int N, int L, const step_cost& c);

// The first frame appears t_or after the run starts, whatever L and K.
double startup(const step_cost& c);

// (T - start-up) / (N - 1), the N - 1 gaps between frames (the paper divides by N); 0 for N = 1.
double interframe(int N, double overall, double startup);

}  // namespace tvvr::model
