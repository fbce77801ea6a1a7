// The calibration remembered between runs: a small file under $XDG_CACHE_HOME/tvvr/, keyed by
// everything the measured costs depend on, never trusted when corrupt, foreign or stale.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "model/calibration.hpp"

namespace tvvr::model {

// What a calibration depends on, as (name, value) pairs in a fixed order: the machine, P, the
// volume's dims and type, image size, sample step, shading, distribution, sync, I/O backend and
// limit. The caller (pipeline::cache_key_of) fills it; two runs share a calibration exactly
// when their keys are equal.
using cache_key = std::vector<std::pair<std::string, std::string>>;

// This machine, as a calibration depends on it: host name, CPU model, online cores.
std::string machine_id();

// $XDG_CACHE_HOME/tvvr, else $HOME/.cache/tvvr; empty when neither is set.
std::filesystem::path cache_dir();

// The file of `key` in `dir`: calibration-<64-bit FNV-1a of the key, hex>.csv.
std::filesystem::path cache_file(const std::filesystem::path& dir, const cache_key& key);

struct cached_calibration {
    calibration cal;               // per group size
    double setup_s = 0;            // run start to first read
    std::map<int, double> cold_s;  // by group size: the first step's extra time
    std::int64_t written = 0;      // seconds since the epoch
};

// Why a cache file was not used: none (found and used), missing (no file: not a warning),
// corrupt (unreadable, a bad row), foreign (another key, or another format), stale (older
// than the age limit).
enum class cache_status { used, missing, corrupt, foreign, stale };

struct cache_lookup {
    cache_status status = cache_status::missing;
    std::optional<cached_calibration> entry;  // set when used
    std::string warning;                      // one line naming the file and the problem; empty when used or missing
};

// Reads the entry of `key` from `dir`. `now` and `max_age_s` in seconds since the epoch.
// Never throws for a bad file: it reports it in the lookup.
cache_lookup load_cached(const std::filesystem::path& dir, const cache_key& key, std::int64_t now,
                         std::int64_t max_age_s);

// Writes the entry of `key` under a temporary name, then renames it; creates `dir`. The file
// is also a calibration CSV that `tvvr model predict --calibration` reads (the key and the
// extra costs are `#` lines after the header). Throws tvvr::error when it cannot write.
void store_cached(const std::filesystem::path& dir, const cache_key& key, const cached_calibration& entry);

// `old` with the group sizes `fresh` measured replaced by them (a run refreshes what it ran).
cached_calibration refreshed(const cached_calibration& old, const cached_calibration& fresh);

}  // namespace tvvr::model
