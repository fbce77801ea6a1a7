// Sweeps over L by closed form or by simulation, and the argmin per criterion.
#include "model/choose.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <string>

#include "common/divisors.hpp"
#include "common/error.hpp"
#include "common/memory.hpp"
#include "metrics/metrics.hpp"
#include "model/simulate.hpp"

namespace tvvr::model {

namespace {

template <typename Predict>
sweep over_partitions(const calibration& cal, int P, int N, int K, Predict&& one) {
    assert(P >= 1 && N >= 1 && K >= 0);  // the callers' edges check what the user asked for
    if (K > 0 && !cal.has_read_split())
        throw error("read-ahead K = " + std::to_string(K) +
                    " needs the split of t_io into disk read and distribution: the calibration has no t_read column");
    sweep out;
    for (int L : divisors(P)) {
        const int p = P / L;
        if (!cal.has(p)) {
            out.skipped.push_back(L);
            continue;
        }
        prediction r = one(cal.at(p), L);
        r.L = L;
        r.group_size = p;
        r.interframe_s = interframe(N, r.overall_s, r.startup_s);
        out.rows.push_back(r);
    }
    if (out.rows.empty()) {
        std::string need;
        for (int L : out.skipped) need += (need.empty() ? "" : ", ") + std::to_string(P / L);
        try {
            cal.at(P);  // throws, listing what the calibration holds
        } catch (const error& e) {
            throw error("P = " + std::to_string(P) + " needs group sizes " + need + "; " + e.what());
        }
    }
    return out;
}

}  // namespace

sweep predict(const calibration& cal, int P, int N, int K) {
    return over_partitions(cal, P, N, K, [&](const step_cost& c, int L) {
        prediction r;
        r.overall_s = K == 0 ? overall_no_readahead(N, L, c) : overall_readahead_unbounded(N, L, c);
        r.startup_s = startup(c);
        return r;
    });
}

namespace {
// A simulation keeps every frame's record (and derive() its gaps); refuse an N whose log could
// not fit rather than end in std::bad_alloc.
void check_simulation_fits(int N) {
    constexpr std::uint64_t per_frame = sizeof(metrics::frame_record) + 4 * sizeof(double);
    const std::uint64_t need = static_cast<std::uint64_t>(N) * per_frame;
    const std::uint64_t memory = usable_memory_bytes();
    if (need > memory / 2)
        throw error("-N " + std::to_string(N) + ": simulating keeps a record of every frame, " + std::to_string(need) +
                    " bytes, more than half of this machine's " + std::to_string(memory) + " bytes of memory; at most " +
                    std::to_string(memory / 2 / per_frame) + " steps");
}
}  // namespace

namespace {
// The sweep of a simulator over every valid L: `run(c, L)` is the simulated run's log.
template <class Simulate>
sweep simulated_sweep(const calibration& cal, int P, int N, int K, Simulate run) {
    check_simulation_fits(N);
    return over_partitions(cal, P, N, K, [&](const step_cost& c, int L) {
        const auto d = metrics::derive(run(c, L));
        prediction r;
        r.overall_s = d.overall_s;
        r.startup_s = d.startup_latency_s;
        return r;
    });
}
}  // namespace

sweep simulate_all(const calibration& cal, int P, int N, int K) {
    return simulated_sweep(cal, P, N, K, [&](const step_cost& c, int L) { return simulate(c, N, L, K); });
}

sweep simulate_all_queued(const calibration& cal, int P, int N, int K, int queue) {
    return simulated_sweep(cal, P, N, K, [&](const step_cost& c, int L) { return simulate_queued(c, N, L, K, queue); });
}

sweep simulate_all(const calibration& cal, int P, const std::vector<int>& reads, int K) {
    return simulated_sweep(cal, P, static_cast<int>(reads.size()), K,
                           [&](const step_cost& c, int L) { return simulate(c, reads, L, K); });
}

sweep simulate_all_queued(const calibration& cal, int P, const std::vector<int>& reads, int K, int queue) {
    return simulated_sweep(cal, P, static_cast<int>(reads.size()), K,
                           [&](const step_cost& c, int L) { return simulate_queued(c, reads, L, K, queue); });
}

sweep sweep_of(model_kind m, bool simulated, const calibration& cal, int P, const std::vector<int>& reads, int K, int queue) {
    const bool frames_are_steps = std::all_of(reads.begin(), reads.end(), [](int r) { return r == 1; });
    const int N = static_cast<int>(reads.size());
    if (frames_are_steps) return sweep_of(m, simulated, cal, P, N, K, queue);
    // The closed forms count one read per frame: a timeline of other shape is simulated.
    if (m == model_kind::tvvr) return simulate_all_queued(cal, P, reads, K, queue);
    return simulate_all(cal, P, reads, K);
}

sweep sweep_of(model_kind m, bool simulated, const calibration& cal, int P, int N, int K, int queue) {
    if (m == model_kind::tvvr) return simulate_all_queued(cal, P, N, K, queue);
    return simulated ? simulate_all(cal, P, N, K) : predict(cal, P, N, K);
}

const prediction& choose(const std::vector<prediction>& rows, criterion c) {
    if (rows.empty()) throw error("choose: no partitioning to choose from");
    auto value = [c](const prediction& r) {
        switch (c) {
            case criterion::overall: return r.overall_s;
            case criterion::startup: return r.startup_s;
            case criterion::interframe: return r.interframe_s;
        }
        return r.overall_s;
    };
    const prediction* best = &rows.front();
    for (const auto& r : rows) {
        const double a = value(r);
        const double b = value(*best);
        const bool tie = std::abs(a - b) <= 1e-9 * std::max(std::abs(a), std::abs(b));
        if (tie ? r.L < best->L : a < b) best = &r;
    }
    return *best;
}

}  // namespace tvvr::model
