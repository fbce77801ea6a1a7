// The per-frame and per-run CSV files of a run (schemas in docs/metrics.md), and the small
// CSV reader/writer they and the model's calibration file share.
#pragma once

#include <array>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "metrics/metrics.hpp"

namespace tvvr::metrics {

// --metrics FILE: one row per frame, sorted by step. Written to FILE.tmp and renamed, so a
// reader never sees half a file. Throws tvvr::error naming the file when it cannot write.
void write_frames_csv(const std::filesystem::path& file, const run_log& log);

// The columns of that file, in order: step, group, then the nine times of frame_csv_times.
std::span<const std::string_view> frame_csv_columns();
// The times of one row, in column order after step and group (NaN: an empty field).
std::array<double, 9> frame_csv_times(const frame_record& f, const run_log& log);

// Reads what write_frames_csv wrote: the frames and frames_written (false when no row has
// a written time). Node records and host_io_busy are not in that file; they stay empty.
run_log read_frames_csv(const std::filesystem::path& file);

// The columns of the summary row after the run options, in order.
std::vector<std::string> summary_derived_columns();

// Whether `file` already has a summary header, and that it is `header` (the run options'
// names, then summary_derived_columns()): false when the file is missing or empty; throws
// tvvr::error naming the first column that differs. append_summary_csv checks the same.
bool check_summary_header(const std::filesystem::path& file, const std::vector<std::string>& header);

// --summary FILE: appends one row (run_options in the given order, then the derived
// figures). Writes the header when the file is new or empty; throws tvvr::error when the
// file's header differs from this row's, naming the first column that differs.
void append_summary_csv(const std::filesystem::path& file,
                        const std::vector<std::pair<std::string, std::string>>& run_options,
                        const derived& d);

namespace csv {

// Shortest text that reads back as the same double; NaN becomes the empty field.
std::string format(double v);

// One field as a double: empty is NaN. Throws tvvr::error "FILE:LINE: column 'NAME': ...".
double parse_double(std::string_view field, const std::filesystem::path& file, int line,
                    std::string_view column);
int parse_int(std::string_view field, const std::filesystem::path& file, int line,
              std::string_view column);

// Fields of one line; double quotes protect commas ("" is a quote inside them).
std::vector<std::string> split(std::string_view line);

// A field quoted when it holds a comma, a quote or a line break.
std::string quote(std::string_view field);

// The whole file as lines (no line ends, trailing blank lines dropped); throws when it
// cannot be opened, is not a regular file or is larger than 256 MiB (common/read_file.hpp).
std::vector<std::string> read_lines(const std::filesystem::path& file);

// Writes text to file.tmp, then renames it over file.
void write_atomically(const std::filesystem::path& file, const std::string& text);

}  // namespace csv
}  // namespace tvvr::metrics
