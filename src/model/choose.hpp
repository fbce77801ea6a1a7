// Predictions for every valid partitioning L of P nodes, and the choice of L for a criterion.
#pragma once

#include <string_view>
#include <vector>

#include "common/names.hpp"
#include "model/calibration.hpp"

namespace tvvr::model {

enum class criterion { overall, startup, interframe };
inline constexpr enum_name<criterion> criterion_names[] = {
    {criterion::overall, "overall"}, {criterion::startup, "startup"}, {criterion::interframe, "interframe"}};
inline std::string_view criterion_name(criterion c) { return name_in(criterion_names, c); }

// Whose pipeline a prediction describes: tvvr's own (simulate_queued: a group's inbox holds a
// step, so the host reads and sends the next step while the group renders), or the paper's
// machine (equations 4.1-4.3: a step's I/O starts only when its group is free).
enum class model_kind { tvvr, paper };
inline constexpr enum_name<model_kind> model_kind_names[] = {{model_kind::tvvr, "tvvr"}, {model_kind::paper, "paper"}};
inline std::string_view model_name(model_kind m) { return name_in(model_kind_names, m); }

struct prediction {
    int L = 0;
    int group_size = 0;  // P / L
    double overall_s = 0;
    double startup_s = 0;
    double interframe_s = 0;  // (overall - startup) / (N - 1); 0 for N = 1
};

struct sweep {
    std::vector<prediction> rows;  // by increasing L
    std::vector<int> skipped;      // valid L whose group size P / L the calibration lacks
};

// P >= 1, N >= 1 and K >= 0 in all three sweeps (asserted).
// Closed form for every valid L whose group size is calibrated: K = 0 is the corrected
// (4.3) for any N; K >= 1 is overall_readahead_unbounded (needs t_read in the calibration,
// and is a lower bound on the simulated time). Throws tvvr::error when no L is calibrated,
// listing the calibrated group sizes.
sweep predict(const calibration& cal, int P, int N, int K);

// The same rows by the discrete-event simulator (simulate.hpp), exact for any K.
sweep simulate_all(const calibration& cal, int P, int N, int K);

// The same rows by simulate_queued: tvvr's pipeline, whose groups hold `queue` steps in their
// inboxes (docs/model.md, "tvvr's pipeline"). K >= 1 needs t_read in the calibration.
sweep simulate_all_queued(const calibration& cal, int P, int N, int K, int queue);

// The rows of `m` for every valid L: tvvr -> simulate_all_queued(queue) (closed form and
// simulation are the same rows); paper -> predict (closed form) or, with `simulated`,
// simulate_all (discrete events, exact for any K).
sweep sweep_of(model_kind m, bool simulated, const calibration& cal, int P, int N, int K, int queue);

// The same for a run of N_frames frames that read N_steps steps (reads[f]: the steps frame f
// reads first, model::timeline_reads; docs/model.md, "Frames and steps"): T(L) with N_steps
// reads and N_frames renders. Every entry 1 is the call above; otherwise both models are
// simulated (their closed forms count one read per frame): tvvr by simulate_queued, the paper's
// machine by simulate, each with the reads per frame.
sweep simulate_all(const calibration& cal, int P, const std::vector<int>& reads, int K);
sweep simulate_all_queued(const calibration& cal, int P, const std::vector<int>& reads, int K, int queue);
sweep sweep_of(model_kind m, bool simulated, const calibration& cal, int P, const std::vector<int>& reads, int K, int queue);

// The row with the least value of the criterion. Ties (within a relative 1e-9) go to the
// smallest L: fewer groups hold fewer volumes in memory at once and start up sooner.
// Throws tvvr::error for no rows.
const prediction& choose(const std::vector<prediction>& rows, criterion c);

}  // namespace tvvr::model
