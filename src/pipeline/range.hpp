// The value range a run maps onto its transfer function: --range, the headers' min/max, or a scan
// of every step read through the I/O manager; one range for the series, or one per step.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "common/value_range.hpp"
#include "io/io_manager.hpp"
#include "io/read_ahead.hpp"
#include "volume/series.hpp"

namespace tvvr::pipeline {

using tvvr::range_mode;  // common/value_range.hpp: the view's settings (render/) name it too

// Where a run's value range came from.
enum class range_source : std::uint8_t { option, header, scan };
const char* range_source_name(range_source r);

struct resolved_range {
    value_range range;  // per-step: the union of the steps' ranges (the span of the legends)
    range_source source = range_source::scan;
    range_mode mode = range_mode::series;
    std::vector<value_range> steps;  // by series step, each widened like `range`; per-step mode only
    std::vector<int> scanned;        // the steps scanned (all of them), when source == scan
    std::vector<int> cached;         // of those, the steps whose min/max came from the cache (not read)
    double scan_seconds = 0;         // how long the scan took (counted in the run's start-up latency)
    int kept = 0;                    // steps whose scan read is also the read that renders them

    // The range frame of series step `step` is normalised by.
    value_range of_step(int step) const {
        return mode == range_mode::per_step ? steps.at(static_cast<std::size_t>(step)) : range;
    }
};

// Read buffers the scan keeps for the run that follows, by series step: the run's read-ahead
// hands them out as if it had just read them (io::read_ahead's `preloaded`), and starts its pool
// with the scan's other buffers (`pool`), so it faults no fresh memory for them.
struct kept_reads {
    std::map<int, io::step_data> by_step;
    std::vector<io::aligned_buffer> pool;
};

struct range_request {
    std::optional<value_range> option;  // --range lo,hi (checked: check_range)
    range_mode mode = range_mode::series;
    bool skip_unreadable = false;  // --on-error skip: a step the scan cannot read is left out
    // The min/max cache's directory (range_cache.hpp; $XDG_CACHE_HOME/tvvr); empty: no cache.
    std::filesystem::path cache_dir;
    io::io_options io;             // the run's I/O options: the scan reads as the run does
    int readahead = 1;             // steps the scan reads ahead of the one it scans (at least 1)
    // Threads the scan reads and scans with, each every other step (range.cpp, scan()); 0: two
    // where the process may use two cores or more, else one. Always one where a step needs
    // decoding (read_as_voxels is false: the format's library may not be thread-safe).
    int lanes = 0;
    // Keeping (resolve_range's `kept`): the scan reads through a pool of this many steps, the
    // run's, and keeps the buffers of the series steps in `keep`, at most pool_steps - 2 of them
    // (two buffers cycle through the other steps), so it holds no more than the run's read-ahead
    // will, whatever the series' length.
    int pool_steps = 0;
    std::vector<int> keep;
};

// Throws tvvr::error naming `what` unless lo < hi and both (and hi - lo) are finite.
void check_range(value_range r, const std::string& what);

// `option` (checked by check_range, in make_plan or by the caller) wins; else the headers' min/max (every step has them); else a scan of every step,
// read through an I/O manager of its own with read-ahead on the calling thread; with a
// `cache_dir` each step's min/max is looked up there first and only the steps missing are read,
// and what a scan finds is stored for the next run (range_cache.hpp). Per step: each
// step's header min/max when every step has them, else the scan. A constant field (lo == hi) is
// widened to [lo, lo + 1] so the transfer function is defined. With skip_unreadable a scanned
// step that cannot be read is left out (of `scanned` too); when none can be read the last
// reason is thrown. With `kept` given, the buffers of the steps in `request.keep` are moved
// there instead of being freed (only a scan reads any). Any thread.
resolved_range resolve_range(const series& s, const range_request& request, kept_reads* kept = nullptr);

// The voxels of a step read as [offset, offset + length) of its data file, in native order:
// empty when `raw` already holds them, else the decoded bytes (gunzip, byte swap, components,
// a bricked store's bricks). Throws tvvr::error naming the file when the voxels are not what
// the header promised.
std::vector<std::byte> decode_read(const series& s, int step, std::span<const std::byte> raw);

}  // namespace tvvr::pipeline
