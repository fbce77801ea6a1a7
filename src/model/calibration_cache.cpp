// The calibration cache: one CSV per key, with the key and the extra costs as comment lines.
#include "model/calibration_cache.hpp"

#include <unistd.h>

#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "common/error.hpp"
#include "common/stream_text.hpp"
#include "metrics/csv.hpp"

namespace tvvr::model {

namespace {

constexpr const char* format_line = "# tvvr calibration cache v1";

std::string clean(std::string v) {
    for (char& c : v)
        if (c == '\n' || c == '\r') c = ' ';
    return v;
}

std::vector<std::string> key_lines(const cache_key& key) {
    std::vector<std::string> out;
    for (const auto& [name, value] : key) out.push_back("# key " + clean(name) + "=" + clean(value));
    return out;
}

bool parse_double(std::string_view s, double& v) {
    auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    return ec == std::errc{} && end == s.data() + s.size();
}
template <class Int>
bool parse_int(std::string_view s, Int& v) {
    auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    return !s.empty() && ec == std::errc{} && end == s.data() + s.size();
}

}  // namespace

std::string machine_id() {
    char host[256] = {};
    if (::gethostname(host, sizeof host - 1) != 0) host[0] = '\0';
    std::string cpu;
    std::ifstream info("/proc/cpuinfo");
    for (std::string l; std::getline(info, l);)
        if (l.rfind("model name", 0) == 0) {
            const auto colon = l.find(':');
            if (colon != std::string::npos) cpu = l.substr(colon + 1);
            while (!cpu.empty() && cpu.front() == ' ') cpu.erase(cpu.begin());
            break;
        }
    return std::string(host) + "/" + (cpu.empty() ? "unknown cpu" : cpu) + "/" +
           std::to_string(::sysconf(_SC_NPROCESSORS_ONLN)) + " cores";
}

std::filesystem::path cache_dir() {
    if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return std::filesystem::path(x) / "tvvr";
    if (const char* h = std::getenv("HOME"); h && *h) return std::filesystem::path(h) / ".cache" / "tvvr";
    return {};
}

std::filesystem::path cache_file(const std::filesystem::path& dir, const cache_key& key) {
    std::uint64_t h = 1469598103934665603ull;  // FNV-1a
    for (const auto& line : key_lines(key))
        for (unsigned char c : line + "\n") h = (h ^ c) * 1099511628211ull;
    char name[64];
    std::snprintf(name, sizeof name, "calibration-%016llx.csv", static_cast<unsigned long long>(h));
    return dir / name;
}

cache_lookup load_cached(const std::filesystem::path& dir, const cache_key& key, std::int64_t now,
                         std::int64_t max_age_s) {
    cache_lookup out;
    const auto file = cache_file(dir, key);
    std::error_code ec;
    if (!std::filesystem::exists(file, ec)) return out;  // missing: nothing to say
    auto refuse = [&](cache_status s, const std::string& why) {
        out.status = s;
        out.warning = file.string() + ": " + why + "; ignoring the cached calibration";
        return out;
    };
    cached_calibration e;
    std::vector<std::string> lines;
    try {
        e.cal = read_calibration_csv(file);
        lines = metrics::csv::read_lines(file);
    } catch (const std::exception& x) {
        return refuse(cache_status::corrupt, std::string("unreadable (") + x.what() + ")");
    }
    bool format = false, written = false;
    std::vector<std::string> keys;
    for (const auto& l : lines) {
        if (l.rfind("#", 0) != 0) continue;
        if (l == format_line) {
            format = true;
        } else if (l.rfind("# key ", 0) == 0) {
            keys.push_back(l);
        } else if (l.rfind("# setup_s ", 0) == 0) {
            if (!parse_double(std::string_view(l).substr(10), e.setup_s) || !(e.setup_s >= 0))
                return refuse(cache_status::corrupt, "bad setup_s line '" + l + "'");
        } else if (l.rfind("# cold_s ", 0) == 0) {
            const std::string_view rest = std::string_view(l).substr(9);
            const auto sp = rest.find(' ');
            int p = 0;
            double v = 0;
            if (sp == std::string_view::npos || !parse_int(rest.substr(0, sp), p) || !parse_double(rest.substr(sp + 1), v) ||
                !(v >= 0) || !e.cal.has(p))
                return refuse(cache_status::corrupt, "bad cold_s line '" + l + "'");
            e.cold_s[p] = v;
        } else if (l.rfind("# written ", 0) == 0) {
            if (!parse_int(std::string_view(l).substr(10), e.written))
                return refuse(cache_status::corrupt, "bad written line '" + l + "'");
            written = true;
        }
    }
    if (!format) return refuse(cache_status::foreign, "not a tvvr calibration cache (no '" + std::string(format_line) + "' line)");
    if (keys != key_lines(key)) return refuse(cache_status::foreign, "measured for another run (its key differs)");
    if (!written) return refuse(cache_status::corrupt, "no '# written' line");
    if (e.written > now + 60 || now - e.written > max_age_s)
        return refuse(cache_status::stale, "stale (written " + std::to_string(now - e.written) + " s ago, the limit is " +
                                               std::to_string(max_age_s) + " s)");
    out.status = cache_status::used;
    out.entry = std::move(e);
    return out;
}

void store_cached(const std::filesystem::path& dir, const cache_key& key, const cached_calibration& entry) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) throw error(dir.string() + ": cannot create the calibration cache directory: " + ec.message());
    const auto file = cache_file(dir, key);
    std::ostringstream out;
    out << calibration_csv(entry.cal);  // the rows, then the comment lines
    out << format_line << '\n';
    for (const auto& l : key_lines(key)) out << l << '\n';
    out << "# setup_s " << metrics::csv::format(entry.setup_s) << '\n';
    for (const auto& [p, v] : entry.cold_s) out << "# cold_s " << p << ' ' << metrics::csv::format(v) << '\n';
    out << "# written " << entry.written << '\n';
    metrics::csv::write_atomically(file, text_of(out));
}

cached_calibration refreshed(const cached_calibration& old, const cached_calibration& fresh) {
    cached_calibration out = old;
    for (const auto& [p, c] : fresh.cal.entries()) out.cal.set(p, c);
    for (const auto& [p, v] : fresh.cold_s) out.cold_s[p] = v;
    if (fresh.setup_s > 0) out.setup_s = fresh.setup_s;
    out.written = fresh.written;
    return out;
}

}  // namespace tvvr::model
