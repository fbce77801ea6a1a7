// Calibration: medians of per-step costs from run logs, and the calibration CSV.
#include "model/calibration.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>

#include "common/error.hpp"
#include "common/stream_text.hpp"
#include "metrics/csv.hpp"

namespace tvvr::model {

void calibration::set(int group_size, const step_cost& c) {
    const std::string what = "calibration for group size " + std::to_string(group_size) + ": ";
    if (group_size < 1) throw error(what + "group size must be at least 1");
    // inf passes every comparison below and ends as -nan in every prediction.
    if (std::isinf(c.t_io) || std::isinf(c.t_or) || std::isinf(c.t_read))
        throw error(what + "times must be finite, got t_io = " + std::to_string(c.t_io) + ", t_or = " +
                    std::to_string(c.t_or) + (std::isnan(c.t_read) ? "" : ", t_read = " + std::to_string(c.t_read)));
    if (!(c.t_io >= 0) || !(c.t_or >= c.t_io))
        throw error(what + "need 0 <= t_io <= t_or, got t_io = " + std::to_string(c.t_io) +
                    ", t_or = " + std::to_string(c.t_or) + " (t_or includes t_io)");
    if (!std::isnan(c.t_read) && !(c.t_read >= 0 && c.t_read <= c.t_io))
        throw error(what + "need 0 <= t_read <= t_io, got t_read = " + std::to_string(c.t_read));
    costs_[group_size] = c;
}

bool calibration::has_read_split() const {
    return std::all_of(costs_.begin(), costs_.end(),
                       [](const auto& e) { return !std::isnan(e.second.t_read); });
}

const step_cost& calibration::at(int group_size) const {
    auto it = costs_.find(group_size);
    if (it != costs_.end()) return it->second;
    std::string have;
    for (const auto& [p, c] : costs_) have += (have.empty() ? "" : ", ") + std::to_string(p);
    throw error("no calibration for group size " + std::to_string(group_size) +
                " (calibrated: " + (have.empty() ? "none" : have) + ")");
}

namespace {
double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}
}  // namespace

calibration calibrate(const std::vector<std::pair<int, metrics::run_log>>& runs) {
    if (runs.empty()) throw error("calibrate: no runs given");
    std::map<int, std::vector<std::array<double, 3>>> samples;  // t_io, t_or, t_read
    for (const auto& [p, log] : runs) {
        if (log.frames.empty())
            throw error("calibrate: the run of group size " + std::to_string(p) + " has no frames");
        for (const auto& f : log.frames)
            samples[p].push_back({f.distributed - f.read_start, metrics::appears(f, log) - f.read_start,
                                  f.read_end - f.read_start});
    }
    calibration cal;
    for (const auto& [p, s] : samples) {
        std::vector<double> io, orr, rd;
        for (const auto& x : s) {
            io.push_back(x[0]);
            orr.push_back(x[1]);
            rd.push_back(x[2]);
        }
        cal.set(p, {median(io), median(orr), median(rd)});
    }
    return cal;
}

calibration calibrate_pipelined(const std::vector<std::pair<int, metrics::run_log>>& runs) {
    if (runs.empty()) throw error("calibrate: no runs given");
    struct acc {
        std::vector<double> read, dist, group;
    };
    std::map<int, acc> by_size;
    for (const auto& [p, log] : runs) {
        if (log.frames.empty())
            throw error("calibrate: the run of group size " + std::to_string(p) + " has no frames");
        acc& a = by_size[p];
        // When the group was done with a step: its last node finished compositing (the host may
        // show the frame later, and several at once when its thread was busy).
        const metrics::run_log& run = log;  // a structured binding cannot be captured in C++20
        auto end = [&run](const metrics::frame_record& f) {
            return std::isnan(f.composite_end) ? metrics::appears(f, run) : f.composite_end;
        };
        std::map<int, std::vector<metrics::frame_record>> by_group;
        for (const auto& f : log.frames) {
            a.read.push_back(f.read_end - f.read_start);
            by_group[f.group].push_back(f);
        }
        for (auto& [g, fr] : by_group) {
            // In order of end: with two steps in flight on a node (dataflow) a later step can end first.
            std::sort(fr.begin(), fr.end(), [&end](const auto& x, const auto& y) { return end(x) < end(y); });
            for (std::size_t i = 0; i < fr.size(); ++i) {
                const auto& f = fr[i];
                if (i == 0 && fr.size() > 1) continue;  // cold: fresh bricks, page faults
                const double free = i == 0 ? f.read_end : end(fr[i - 1]);
                a.dist.push_back(std::max(0.0, f.distributed - std::max(f.read_end, free)));
                a.group.push_back(end(f) - std::max(f.distributed, free));
            }
        }
    }
    calibration cal;
    for (auto& [p, a] : by_size) {
        const double t_read = median(a.read);
        const double t_io = t_read + median(a.dist);
        // The mean, not the median: when a node interleaves two steps (dataflow), gaps between
        // ends alternate short and long, and only their sum is the group's time.
        double sum = 0;
        for (double x : a.group) sum += x;
        cal.set(p, {t_io, t_io + std::max(0.0, sum / static_cast<double>(a.group.size())), t_read});
    }
    return cal;
}

calibration on_shared_cores(const calibration& cal, int P, int cores) {
    if (P < 1 || cores < 1)
        throw error("on_shared_cores: need P >= 1 and cores >= 1, got P = " + std::to_string(P) +
                    ", cores = " + std::to_string(cores));
    const double machine = std::max(1.0, static_cast<double>(P) / cores);
    calibration out;
    for (const auto& [p, c] : cal.entries()) {
        const double alone = std::max(1.0, static_cast<double>(p) / cores);
        step_cost s = c;
        s.t_or = c.t_io + (c.t_or - c.t_io) * machine / alone;
        out.set(p, s);
    }
    return out;
}

void write_calibration_csv(const std::filesystem::path& file, const calibration& c) {
    metrics::csv::write_atomically(file, calibration_csv(c));
}

std::string calibration_csv(const calibration& c) {
    const bool split = c.has_read_split();
    std::ostringstream out;
    out << "group_size,t_io,t_or" << (split ? ",t_read" : "") << '\n';
    for (const auto& [p, s] : c.entries()) {
        out << p << ',' << metrics::csv::format(s.t_io) << ',' << metrics::csv::format(s.t_or);
        if (split) out << ',' << metrics::csv::format(s.t_read);
        out << '\n';
    }
    return text_of(out);
}

calibration read_calibration_csv(const std::filesystem::path& file) {
    namespace csv = metrics::csv;
    const auto lines = csv::read_lines(file);
    if (lines.empty()) throw error(file.string() + ": empty, expected header group_size,t_io,t_or");
    const auto header = csv::split(lines[0]);
    const bool split = header.size() == 4 && header[3] == "t_read";
    if (header.size() < 3 || header[0] != "group_size" || header[1] != "t_io" ||
        header[2] != "t_or" || (header.size() == 4 && !split) || header.size() > 4)
        throw error(file.string() + ":1: expected header group_size,t_io,t_or[,t_read]");
    calibration cal;
    for (std::size_t i = 1; i < lines.size(); ++i) {
        const int line = static_cast<int>(i) + 1;
        if (lines[i].empty() || lines[i][0] == '#') continue;  // a person may comment a file
        const auto f = csv::split(lines[i]);
        if (f.size() != header.size())
            throw error(file.string() + ":" + std::to_string(line) + ": expected " +
                        std::to_string(header.size()) + " fields, got " + std::to_string(f.size()));
        const int p = csv::parse_int(f[0], file, line, "group_size");
        step_cost c{csv::parse_double(f[1], file, line, "t_io"),
                    csv::parse_double(f[2], file, line, "t_or"),
                    split ? csv::parse_double(f[3], file, line, "t_read") : std::nan("")};
        if (cal.has(p))
            throw error(file.string() + ":" + std::to_string(line) + ": group size " +
                        std::to_string(p) + " given twice");
        try {
            cal.set(p, c);
        } catch (const error& e) {
            throw error(file.string() + ":" + std::to_string(line) + ": " + e.what());
        }
    }
    if (cal.entries().empty()) throw error(file.string() + ": no rows");
    return cal;
}

}  // namespace tvvr::model
