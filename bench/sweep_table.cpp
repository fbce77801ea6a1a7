// Sweep rows: grouping repeats into medians and spreads, the two CSV schemas, reading runs back.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>

#include "bench_common.hpp"
#include "common/error.hpp"
#include "metrics/csv.hpp"

namespace tvvr::bench {
namespace {

std::string num(double v) { return metrics::csv::format(v); }

// The columns of a run row, in order, each with how to write and read it.
struct column {
    const char* name;
    std::function<std::string(const sweep_run&)> get;
    std::function<void(sweep_run&, const std::string&)> set;
};

#define TVVR_INT(NAME, FIELD) \
    column{NAME, [](const sweep_run& r) { return std::to_string(r.FIELD); }, \
           [](sweep_run& r, const std::string& v) { r.FIELD = std::stoi(v); }}
#define TVVR_DBL(NAME, FIELD) \
    column{NAME, [](const sweep_run& r) { return num(r.FIELD); }, \
           [](sweep_run& r, const std::string& v) { r.FIELD = v.empty() ? NAN : std::stod(v); }}
#define TVVR_STR(NAME, FIELD) \
    column{NAME, [](const sweep_run& r) { return metrics::csv::quote(r.FIELD); }, \
           [](sweep_run& r, const std::string& v) { r.FIELD = v; }}

const std::vector<column>& run_columns() {
    static const std::vector<column> cols = {
        TVVR_INT("P", key.P), TVVR_INT("L", key.L), TVVR_INT("group_size", group_size), TVVR_INT("K", key.K),
        column{"partitions", [](const sweep_run& r) { return std::string(r.key.automatic ? "auto" : "fixed"); },
               [](sweep_run& r, const std::string& v) { r.key.automatic = v == "auto"; }},
        TVVR_STR("image", image), TVVR_STR("distribution", key.distribution), TVVR_STR("sync", key.sync),
        TVVR_STR("io", io), TVVR_DBL("bandwidth_mbps", key.bandwidth_mbps),
        column{"pinned", [](const sweep_run& r) { return std::string(r.pinned ? "1" : "0"); },
               [](sweep_run& r, const std::string& v) { r.pinned = v == "1"; }},
        TVVR_STR("dataset", dataset), TVVR_INT("frames", frames), TVVR_INT("repeat", repeat),
        TVVR_DBL("startup_latency_s", startup_s), TVVR_DBL("overall_s", overall_s), TVVR_DBL("interframe_s", interframe_s),
        TVVR_DBL("gap_max_s", gap_max_s), TVVR_DBL("gap_spread_s", gap_spread_s), TVVR_DBL("t_io_mean_s", t_io_s),
        TVVR_DBL("t_or_mean_s", t_or_s), TVVR_DBL("node_utilisation", node_utilisation),
        TVVR_DBL("io_utilisation", io_utilisation), TVVR_DBL("receive_s", receive_s), TVVR_DBL("init_s", init_s),
        TVVR_DBL("raycast_s", raycast_s), TVVR_DBL("composite_s", composite_s), TVVR_DBL("deliver_s", deliver_s),
        TVVR_DBL("pred_overall_s", pred_overall_s), TVVR_DBL("pred_startup_s", pred_startup_s),
        TVVR_DBL("pred_interframe_s", pred_interframe_s), TVVR_DBL("paper_overall_s", paper_overall_s),
        TVVR_DBL("paper_startup_s", paper_startup_s), TVVR_DBL("setup_s", setup_s),
        TVVR_DBL("calibration_s", calibration_s), TVVR_DBL("cal_t_io", cal_t_io), TVVR_DBL("cal_t_or", cal_t_or),
        TVVR_DBL("cal_t_read", cal_t_read),
    };
    return cols;
}

#undef TVVR_INT
#undef TVVR_DBL
#undef TVVR_STR

stats of(const std::vector<sweep_run>& runs, double sweep_run::*field) {
    std::vector<double> xs;
    for (const auto& r : runs)
        if (!std::isnan(r.*field)) xs.push_back(r.*field);
    return summarize(xs);
}

}  // namespace

std::vector<sweep_summary> summarize_sweep(const std::vector<sweep_run>& runs) {
    std::map<sweep_key, std::vector<sweep_run>> groups;
    for (const auto& r : runs) groups[r.key].push_back(r);
    std::vector<sweep_summary> out;
    for (const auto& [key, rs] : groups) {
        sweep_summary s;
        s.key = key;
        s.group_size = rs.front().group_size;
        s.frames = rs.front().frames;
        s.n = static_cast<int>(rs.size());
        s.overall = of(rs, &sweep_run::overall_s);
        s.startup = of(rs, &sweep_run::startup_s);
        s.interframe = of(rs, &sweep_run::interframe_s);
        s.t_io = of(rs, &sweep_run::t_io_s);
        s.t_or = of(rs, &sweep_run::t_or_s);
        s.gap_max = of(rs, &sweep_run::gap_max_s);
        s.receive = of(rs, &sweep_run::receive_s);
        s.init = of(rs, &sweep_run::init_s);
        s.raycast = of(rs, &sweep_run::raycast_s);
        s.composite = of(rs, &sweep_run::composite_s);
        s.deliver = of(rs, &sweep_run::deliver_s);
        s.pred_overall = of(rs, &sweep_run::pred_overall_s);
        s.pred_startup = of(rs, &sweep_run::pred_startup_s);
        s.pred_interframe = of(rs, &sweep_run::pred_interframe_s);
        s.paper_overall = of(rs, &sweep_run::paper_overall_s);
        s.calibration = of(rs, &sweep_run::calibration_s);
        s.cal_t_io = of(rs, &sweep_run::cal_t_io);
        s.cal_t_or = of(rs, &sweep_run::cal_t_or);
        s.cal_t_read = of(rs, &sweep_run::cal_t_read);
        std::vector<double> with;  // the user waits for the calibration too: it counts
        for (const auto& r : rs) with.push_back(r.overall_s + (key.automatic ? r.calibration_s : 0.0));
        s.overall_with_calibration = summarize(with);
        out.push_back(s);
    }
    return out;
}

const sweep_summary* best_fixed(const std::vector<sweep_summary>& rows, const sweep_key& like) {
    const sweep_summary* best = nullptr;
    for (const auto& r : rows) {
        if (r.key.automatic || r.key.P != like.P || r.key.K != like.K || r.key.distribution != like.distribution ||
            r.key.sync != like.sync || r.key.bandwidth_mbps != like.bandwidth_mbps)
            continue;
        if (!best || r.overall.median < best->overall.median) best = &r;  // ties: the first, smallest L
    }
    return best;
}

std::string sweep_run_header() {
    std::string h;
    for (const auto& c : run_columns()) h += (h.empty() ? "" : ",") + std::string(c.name);
    return h;
}

std::string sweep_run_fields(const sweep_run& r) {
    std::string f;
    bool first = true;
    for (const auto& c : run_columns()) {
        if (!first) f += ',';
        first = false;
        f += c.get(r);
    }
    return f;
}

std::string sweep_summary_header() {
    return "P,L,group_size,K,partitions,distribution,sync,bandwidth_mbps,frames,n,"
           "overall_median_s,overall_min_s,overall_max_s,startup_median_s,startup_min_s,startup_max_s,"
           "interframe_median_s,interframe_min_s,interframe_max_s,gap_max_median_s,t_io_median_s,t_or_median_s,"
           "receive_median_s,init_median_s,raycast_median_s,composite_median_s,deliver_median_s,"
           "pred_overall_median_s,pred_startup_median_s,pred_interframe_median_s,paper_overall_median_s,"
           "pred_error,paper_error,calibration_median_s,overall_with_calibration_median_s,"
           "overall_with_calibration_min_s,overall_with_calibration_max_s,cal_t_io_median_s,cal_t_or_median_s,"
           "cal_t_read_median_s";
}

std::string sweep_summary_fields(const sweep_summary& s) {
    std::string f = std::to_string(s.key.P) + "," + std::to_string(s.key.L) + "," + std::to_string(s.group_size) + "," +
                    std::to_string(s.key.K) + "," + (s.key.automatic ? "auto" : "fixed") + "," + s.key.distribution + "," +
                    s.key.sync + "," + num(s.key.bandwidth_mbps) + "," + std::to_string(s.frames) + "," +
                    std::to_string(s.n);
    for (double v : {s.overall.median, s.overall.min, s.overall.max, s.startup.median, s.startup.min, s.startup.max,
                     s.interframe.median, s.interframe.min, s.interframe.max, s.gap_max.median, s.t_io.median,
                     s.t_or.median, s.receive.median, s.init.median, s.raycast.median, s.composite.median,
                     s.deliver.median, s.pred_overall.median, s.pred_startup.median, s.pred_interframe.median,
                     s.paper_overall.median, s.pred_error(), s.paper_error(), s.calibration.median,
                     s.overall_with_calibration.median, s.overall_with_calibration.min, s.overall_with_calibration.max,
                     s.cal_t_io.median, s.cal_t_or.median, s.cal_t_read.median})
        f += "," + num(v);
    return f;
}

std::vector<sweep_run> read_sweep_runs(const std::string& path) {
    const auto lines = metrics::csv::read_lines(path);
    if (lines.empty()) throw error(path + ": empty, expected a sweep run CSV");
    const auto header = metrics::csv::split(lines[0]);
    std::vector<int> where;  // index in the file of each run column
    for (const auto& c : run_columns()) {
        auto it = std::find(header.begin(), header.end(), c.name);
        if (it == header.end()) throw error(path + ":1: no column '" + std::string(c.name) + "'");
        where.push_back(static_cast<int>(it - header.begin()));
    }
    std::vector<sweep_run> runs;
    for (std::size_t i = 1; i < lines.size(); ++i) {
        if (lines[i].empty() || lines[i][0] == '#') continue;
        const auto f = metrics::csv::split(lines[i]);
        if (f.size() != header.size())
            throw error(path + ":" + std::to_string(i + 1) + ": expected " + std::to_string(header.size()) +
                        " fields, got " + std::to_string(f.size()));
        sweep_run r;
        try {
            for (std::size_t c = 0; c < where.size(); ++c) run_columns()[c].set(r, f[static_cast<std::size_t>(where[c])]);
        } catch (const std::exception&) {
            throw error(path + ":" + std::to_string(i + 1) + ": a field is not a number");
        }
        runs.push_back(r);
    }
    return runs;
}

}  // namespace tvvr::bench
