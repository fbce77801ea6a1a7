// The per-step min/max remembered between runs: one small file per step under a cache directory
// ($XDG_CACHE_HOME/tvvr/ranges/), keyed by the step's files (path, device, inode, size, mtime and
// ctime to the nanosecond) and everything its decoding depends on. A file that does not match its
// step exactly, or does not parse, is ignored, never trusted.
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>

#include "common/value_range.hpp"
#include "volume/series.hpp"

namespace tvvr::pipeline {

// The most a cache file may hold (read with read_control_file): a key is a few hundred bytes.
inline constexpr std::size_t range_cache_limit_bytes = std::size_t{64} << 10;

// What the min/max of step `step` depends on, as text: the format version, the canonical paths
// and identities (stat) of its data file and of its header file when that is another, the byte
// range, the encoding and its parameters (variable, byte order, components, CF masks and
// packing) and the series' voxel type and dimensions. nullopt when a file cannot be stat'ed, or
// when it changed too recently to tell a later rewrite from it: less than two ticks of the file
// system's clock (CLOCK_REALTIME_COARSE's resolution; two seconds where the timestamps carry no
// nanoseconds) before now, since a rewrite within the same tick leaves mtime and ctime alone.
// Any thread.
std::optional<std::string> step_cache_key(const series& s, int step);

// The file of `key` in `dir`: ranges/<64-bit FNV-1a of the key, hex>.
std::filesystem::path range_cache_file(const std::filesystem::path& dir, const std::string& key);

// The range stored for `key` in `dir`, when a file is there whose key is exactly `key` and whose
// range parses (two finite numbers, lo <= hi); nullopt otherwise (missing, corrupt, another
// step's, too large). Never throws for a bad file.
std::optional<value_range> load_step_range(const std::filesystem::path& dir, const std::string& key);

// Writes `r` for `key` under a temporary name, then renames it (common/write_file.hpp), creating
// the directory. Returns false, writing nothing, when it cannot: a cache that cannot be written
// costs the next run a scan and nothing else.
bool store_step_range(const std::filesystem::path& dir, const std::string& key, value_range r);

}  // namespace tvvr::pipeline
