// CSV of frames and runs: shortest round-trip numbers, header checks, atomic writes.
#include "metrics/csv.hpp"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <system_error>

#include "common/error.hpp"
#include "common/read_file.hpp"
#include "common/stream_text.hpp"
#include "common/write_file.hpp"

namespace tvvr::metrics {
namespace csv {

std::string format(double v) {
    if (std::isnan(v)) return {};
    std::array<char, 64> buf{};
    auto [end, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), v);
    if (ec != std::errc{}) throw error("csv: cannot format a number");
    return {buf.data(), end};
}

namespace {
[[noreturn]] void bad(const std::filesystem::path& file, int line, std::string_view column,
                      std::string_view field, std::string_view what) {
    throw error(file.string() + ":" + std::to_string(line) + ": column '" + std::string(column) +
                "': " + std::string(what) + " '" + std::string(field) + "'");
}
}  // namespace

double parse_double(std::string_view field, const std::filesystem::path& file, int line,
                    std::string_view column) {
    if (field.empty()) return std::numeric_limits<double>::quiet_NaN();
    double v = 0;
    auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), v);
    if (ec != std::errc{} || end != field.data() + field.size())
        bad(file, line, column, field, "expected a number, got");
    return v;
}

int parse_int(std::string_view field, const std::filesystem::path& file, int line,
              std::string_view column) {
    int v = 0;
    auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), v);
    if (field.empty() || ec != std::errc{} || end != field.data() + field.size())
        bad(file, line, column, field, "expected an integer, got");
    return v;
}

std::vector<std::string> split(std::string_view line) {
    std::vector<std::string> out(1);
    bool quoted = false;
    for (std::size_t i = 0; i < line.size(); ++i) {
        const char c = line[i];
        if (quoted) {
            if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
                out.back() += '"';
                ++i;
            } else if (c == '"') {
                quoted = false;
            } else {
                out.back() += c;
            }
        } else if (c == '"') {
            quoted = true;
        } else if (c == ',') {
            out.emplace_back();
        } else if (c != '\r') {
            out.back() += c;
        }
    }
    return out;
}

std::string quote(std::string_view field) {
    if (field.find_first_of(",\"\n\r") == std::string_view::npos) return std::string(field);
    std::string out = "\"";
    for (char c : field) {
        if (c == '"') out += '"';
        out += c;
    }
    return out + '"';
}

std::vector<std::string> read_lines(const std::filesystem::path& file) {
    // Bounded, and a FIFO or a device refused at once (common/read_file.hpp).
    const std::string text = read_control_file(file, csv_limit_bytes, "a CSV file");
    std::vector<std::string> lines;
    for (std::size_t at = 0; at < text.size();) {
        const std::size_t end = std::min(text.find('\n', at), text.size());
        lines.emplace_back(text, at, end - at);
        at = end + 1;
    }
    while (!lines.empty() && lines.back().find_first_not_of(" \r\t") == std::string::npos)
        lines.pop_back();
    return lines;
}

void write_atomically(const std::filesystem::path& file, const std::string& text) {
    // A temporary that is removed on failure: no .tmp and no half file survive a full disk.
    replace_file(file, text);
}

}  // namespace csv

namespace {

// The timing columns, then the camera of each frame (files from before the camera columns, with
// the first 11 only, still read).
constexpr std::array<std::string_view, 29> frame_columns = {
    "step", "group", "read_start_s", "read_end_s", "distributed_s", "init_end_s",
    "raycast_end_s", "composite_end_s", "assembled_s", "written_s", "appears_s",
    "azimuth_deg", "elevation_deg", "distance", "fov_deg", "roll_deg", "zoom", "focus_x", "focus_y", "focus_z", "L",
    "time", "clipped", "range_lo", "range_hi", "range", "frame", "weight", "decode_end_s"};
constexpr std::size_t camera_columns = 20;  // files from before the L column (L reads as 0, unknown)
constexpr std::size_t l_columns = 21;       // files from before the time and clipped columns
constexpr std::size_t clipped_columns = 23; // files from before the range columns
constexpr std::size_t range_columns = 26;   // files from before the timeline (frame = step, weight 0)
constexpr std::size_t timeline_columns = 28; // files from before the decode stage (decode_end_s empty)
constexpr std::size_t timing_columns = 11;

std::string join(const std::vector<std::string>& fields) {
    std::string out;
    for (std::size_t i = 0; i < fields.size(); ++i) {
        if (i) out += ',';
        out += csv::quote(fields[i]);
    }
    return out;
}

}  // namespace

std::span<const std::string_view> frame_csv_columns() { return frame_columns; }

std::array<double, 9> frame_csv_times(const frame_record& f, const run_log& log) {
    return {f.read_start, f.read_end, f.distributed, f.init_end, f.raycast_end,
            f.composite_end, f.assembled, f.written, appears(f, log)};
}

void write_frames_csv(const std::filesystem::path& file, const run_log& log) {
    std::vector<frame_record> frames = log.frames;
    std::sort(frames.begin(), frames.end(),
              [](const frame_record& a, const frame_record& b) { return a.frame < b.frame; });
    std::ostringstream out;
    out << join({frame_columns.begin(), frame_columns.end()}) << '\n';
    for (const auto& f : frames) {
        out << f.step << ',' << f.group;
        for (double t : frame_csv_times(f, log))
            out << ',' << csv::format(t);
        const auto cam = std::find_if(log.cameras.begin(), log.cameras.end(), [&](const frame_camera& c) { return c.frame == f.frame; });
        if (cam == log.cameras.end()) {
            out << ",,,,,,,,,";  // camera unknown (a log from elsewhere)
        } else {
            for (double v : {cam->azimuth_deg, cam->elevation_deg, cam->distance, cam->fov_deg, cam->roll_deg, cam->zoom,
                             cam->focus[0], cam->focus[1], cam->focus[2]})
                out << ',' << csv::format(v);
        }
        out << ',' << f.partitions << ',' << csv::format(f.time) << ',' << csv::format(f.clipped) << ','
            << csv::format(f.range_lo) << ',' << csv::format(f.range_hi) << ',' << (f.range_per_step ? "per-step" : "series")
            << ',' << f.frame << ',' << csv::format(static_cast<double>(f.weight)) << ',' << csv::format(f.decode_end) << '\n';
    }
    csv::write_atomically(file, text_of(out));
}

run_log read_frames_csv(const std::filesystem::path& file) {
    const auto lines = csv::read_lines(file);
    if (lines.empty()) throw error(file.string() + ": empty, expected a frames CSV header");
    const auto header = csv::split(lines[0]);
    const std::size_t columns = header.size() == timing_columns   ? timing_columns
                                : header.size() == camera_columns ? camera_columns
                                : header.size() == l_columns      ? l_columns
                                : header.size() == clipped_columns ? clipped_columns
                                : header.size() == range_columns  ? range_columns
                                : header.size() == timeline_columns ? timeline_columns
                                                                  : frame_columns.size();
    if (!std::equal(header.begin(), header.end(), frame_columns.begin(), frame_columns.begin() + static_cast<std::ptrdiff_t>(columns)))
        throw error(file.string() + ":1: not a tvvr frames CSV (expected header starting 'step,group,read_start_s')");
    run_log log;
    log.frames_written = false;
    for (std::size_t i = 1; i < lines.size(); ++i) {
        const int line = static_cast<int>(i) + 1;
        const auto fields = csv::split(lines[i]);
        if (fields.size() != columns)
            throw error(file.string() + ":" + std::to_string(line) + ": expected " +
                        std::to_string(columns) + " fields, got " +
                        std::to_string(fields.size()));
        auto num = [&](std::size_t c) { return csv::parse_double(fields[c], file, line, frame_columns[c]); };
        frame_record f;
        f.step = csv::parse_int(fields[0], file, line, frame_columns[0]);
        f.group = csv::parse_int(fields[1], file, line, frame_columns[1]);
        f.read_start = num(2);
        f.read_end = num(3);
        f.distributed = num(4);
        f.init_end = num(5);
        f.raycast_end = num(6);
        f.composite_end = num(7);
        f.assembled = num(8);
        f.written = num(9);
        if (columns >= l_columns) f.partitions = csv::parse_int(fields[20], file, line, frame_columns[20]);
        if (columns >= clipped_columns) {
            f.time = num(21);
            f.clipped = num(22);
        }
        f.frame = f.step;
        if (columns >= timeline_columns) {
            f.frame = csv::parse_int(fields[26], file, line, frame_columns[26]);
            f.weight = static_cast<float>(num(27));
        }
        if (columns == frame_columns.size()) f.decode_end = num(28);
        if (columns >= range_columns) {
            f.range_lo = num(23);
            f.range_hi = num(24);
            if (fields[25] != "series" && fields[25] != "per-step")
                throw error(file.string() + ":" + std::to_string(line) + ": range: expected series or per-step, got '" +
                            fields[25] + "'");
            f.range_per_step = fields[25] == "per-step";
        }
        if (columns >= camera_columns && !fields[11].empty()) {
            frame_camera c;
            c.frame = f.frame;
            c.azimuth_deg = num(11);
            c.elevation_deg = num(12);
            c.distance = num(13);
            c.fov_deg = num(14);
            c.roll_deg = num(15);
            c.zoom = num(16);
            c.focus = {num(17), num(18), num(19)};
            log.cameras.push_back(c);
        }
        if (!std::isnan(f.written)) log.frames_written = true;
        log.frames.push_back(f);
    }
    return log;
}

std::vector<std::string> summary_derived_columns() {
    return {"frames",          "startup_latency_s", "overall_s",        "interframe_s",
            "gap_max_s",       "gap_spread_s",      "t_io_mean_s",      "t_or_mean_s",
            "node_utilisation", "io_utilisation"};
}

bool check_summary_header(const std::filesystem::path& file, const std::vector<std::string>& header) {
    std::error_code ec;
    if (!std::filesystem::exists(file, ec) || std::filesystem::file_size(file, ec) == 0 || ec) return false;
    const auto lines = csv::read_lines(file);
    if (lines.empty()) return false;
    const auto have = csv::split(lines[0]);
    if (have != header) {
        std::size_t i = 0;
        while (i < have.size() && i < header.size() && have[i] == header[i]) ++i;
        const std::string theirs = i < have.size() ? "'" + have[i] + "'" : "nothing";
        const std::string ours = i < header.size() ? "'" + header[i] + "'" : "nothing";
        throw error(file.string() + ": summary header differs at column " + std::to_string(i + 1) + ": the file has " +
                    theirs + ", this run writes " + ours + "; use another --summary file");
    }
    return true;
}

void append_summary_csv(const std::filesystem::path& file,
                        const std::vector<std::pair<std::string, std::string>>& run_options,
                        const derived& d) {
    std::vector<std::string> header;
    std::vector<std::string> row;
    for (const auto& [name, value] : run_options) {
        header.push_back(name);
        row.push_back(value);
    }
    for (auto& c : summary_derived_columns()) header.push_back(std::move(c));
    row.push_back(std::to_string(d.frames));
    for (double v : {d.startup_latency_s, d.overall_s, d.interframe_s, d.gap_max_s,
                     d.gap_spread_s, d.t_io_mean_s, d.t_or_mean_s, d.node_utilisation,
                     d.io_utilisation})
        row.push_back(csv::format(v));

    const bool write_header = !check_summary_header(file, header);
    std::string text = (write_header ? join(header) + '\n' : std::string()) + join(row) + '\n';
    if (write_header) {
        // A new (or empty) file appears whole, never as a 0-byte or header-only file.
        replace_file(file, text);
        return;
    }
    // One appended write; on failure the file is cut back to its old length, so a full disk
    // leaves the rows that were there and no half row.
    std::error_code size_ec;
    const auto old_size = std::filesystem::file_size(file, size_ec);
    try {
        write_bytes_checked(file, std::as_bytes(std::span(text.data(), text.size())), file, O_APPEND);
    } catch (...) {
        if (!size_ec) ::truncate(file.c_str(), static_cast<off_t>(old_size));
        throw;
    }
}

}  // namespace tvvr::metrics
