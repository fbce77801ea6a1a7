// The min/max cache's keys, files and their checks.
#include "pipeline/range_cache.hpp"

#include <sys/stat.h>
#include <time.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <system_error>

#include "common/error.hpp"
#include "common/read_file.hpp"
#include "common/write_file.hpp"

namespace tvvr::pipeline {
namespace {

// Bump when what a cached range means changes (the scan's rules, the key's fields).
constexpr const char* format_line = "tvvr step range 1";

std::int64_t ns_of(const timespec& t) { return static_cast<std::int64_t>(t.tv_sec) * 1000000000 + t.tv_nsec; }

std::string number(double v) {
    char b[64];
    const auto [p, ec] = std::to_chars(b, b + sizeof b, v);  // shortest text that reads back to v
    return ec == std::errc{} ? std::string(b, p) : std::string("?");
}

// "path=... id=dev:ino:size:mtime:ctime": nullopt when the file cannot be stat'ed or changed
// less than two ticks of the file system's clock before `now_ns`.
std::optional<std::string> file_identity(const std::filesystem::path& path, std::int64_t now_ns, std::int64_t tick_ns) {
    std::error_code ec;
    const std::filesystem::path canonical = std::filesystem::weakly_canonical(std::filesystem::absolute(path, ec), ec);
    if (ec) return std::nullopt;
    struct stat st {};
    if (::stat(canonical.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) return std::nullopt;
    const std::int64_t m = ns_of(st.st_mtim), c = ns_of(st.st_ctim);
    // Timestamps without nanoseconds: a file system that keeps whole seconds (or two, FAT).
    const std::int64_t window = st.st_mtim.tv_nsec == 0 && st.st_ctim.tv_nsec == 0 ? 2'000'000'000 : 2 * tick_ns;
    if (now_ns - std::max(m, c) < window) return std::nullopt;
    return canonical.string() + "\n  id " + std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino) + ":" +
           std::to_string(st.st_size) + ":" + std::to_string(m) + ":" + std::to_string(c);
}

}  // namespace

std::optional<std::string> step_cache_key(const series& s, int step) {
    const step_file& f = s.steps.at(static_cast<std::size_t>(step));
    timespec now{}, res{};
    if (::clock_gettime(CLOCK_REALTIME, &now) != 0) return std::nullopt;
    // The coarse clock is what stamps files; at least a millisecond, in case it reports less.
    const std::int64_t tick = ::clock_getres(CLOCK_REALTIME_COARSE, &res) == 0 ? std::max<std::int64_t>(ns_of(res), 1000000) : 10000000;
    const auto data = file_identity(f.data, ns_of(now), tick);
    if (!data) return std::nullopt;
    std::string key = std::string(format_line) + "\ndata " + *data;
    if (f.source != f.data) {
        const auto source = file_identity(f.source, ns_of(now), tick);
        if (!source) return std::nullopt;
        key += "\nheader " + *source;
    }
    const cf_values& cf = f.cf;
    auto opt = [](const std::optional<double>& v) { return v ? number(*v) : std::string("-"); };
    key += "\nbytes " + std::to_string(f.offset) + "+" + std::to_string(f.length) + "\nencoding " + encoding_name(f) +
           "\nvariable " + std::string(step_variable(f)) + " " + std::to_string(step_time_index(f)) + "\nstored " +
           std::string(scalar_name(f.stored)) + (f.big_endian ? " big-endian " : " little-endian ") +
           std::to_string(f.components) + " " + std::to_string(f.component) + "\ncf " + opt(cf.fill_value) + " " +
           opt(cf.missing_value) + " " + opt(cf.valid_min) + " " + opt(cf.valid_max) + " " + number(cf.scale) + " " +
           number(cf.offset) + "\nvoxels " + std::string(scalar_name(s.type)) + " " + std::to_string(s.dims.x) + "x" +
           std::to_string(s.dims.y) + "x" + std::to_string(s.dims.z) + (s.bricked ? " bricked" : "");
    return key;
}

std::filesystem::path range_cache_file(const std::filesystem::path& dir, const std::string& key) {
    std::uint64_t h = 1469598103934665603ull;  // FNV-1a
    for (const unsigned char c : key) h = (h ^ c) * 1099511628211ull;
    char name[32];
    std::snprintf(name, sizeof name, "%016llx", static_cast<unsigned long long>(h));
    return dir / "ranges" / name;
}

std::optional<value_range> load_step_range(const std::filesystem::path& dir, const std::string& key) {
    std::string text;
    try {
        text = read_control_file(range_cache_file(dir, key), range_cache_limit_bytes, "a tvvr min/max cache file");
    } catch (const error&) {
        return std::nullopt;  // missing, unreadable, too large, not a regular file
    }
    // The key, then "range LO HI": anything else (another step's key under a colliding name, a
    // torn or edited file) is not this step's.
    const std::string head = key + "\nrange ";
    if (text.size() <= head.size() || text.compare(0, head.size(), head) != 0 || text.back() != '\n') return std::nullopt;
    const char* p = text.data() + head.size();
    const char* end = text.data() + text.size() - 1;
    value_range r;
    auto [q, ec] = std::from_chars(p, end, r.lo);
    if (ec != std::errc{} || q == end || *q != ' ') return std::nullopt;
    auto [e, ec2] = std::from_chars(q + 1, end, r.hi);
    if (ec2 != std::errc{} || e != end) return std::nullopt;
    if (!std::isfinite(r.lo) || !std::isfinite(r.hi) || !(r.lo <= r.hi)) return std::nullopt;
    return r;
}

bool store_step_range(const std::filesystem::path& dir, const std::string& key, value_range r) {
    const std::filesystem::path file = range_cache_file(dir, key);
    std::error_code ec;
    std::filesystem::create_directories(file.parent_path(), ec);
    if (ec) return false;
    const std::string text = key + "\nrange " + number(r.lo) + " " + number(r.hi) + "\n";
    try {
        write_whole_file(file, {std::as_bytes(std::span(text.data(), text.size()))});
    } catch (const error&) {
        return false;
    }
    return true;
}

}  // namespace tvvr::pipeline
