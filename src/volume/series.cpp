// Series discovery and step decoding; see series.hpp for the rules.
#include "volume/series.hpp"

#include <glob.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <set>

#include "common/checked.hpp"
#include "common/error.hpp"
#include "common/list_dir.hpp"
#include "common/memory.hpp"
#include "common/regular_file.hpp"
#include "volume/reader.hpp"

namespace tvvr {
namespace fs = std::filesystem;

bool natural_less(std::string_view a, std::string_view b) {
    std::size_t i = 0, j = 0;
    auto digit = [](char c) { return c >= '0' && c <= '9'; };
    while (i < a.size() && j < b.size()) {
        if (digit(a[i]) && digit(b[j])) {
            std::size_t ie = i, je = j;
            while (ie < a.size() && digit(a[ie])) ++ie;
            while (je < b.size() && digit(b[je])) ++je;
            std::string_view da = a.substr(i, ie - i), db = b.substr(j, je - j);
            while (da.size() > 1 && da.front() == '0') da.remove_prefix(1);
            while (db.size() > 1 && db.front() == '0') db.remove_prefix(1);
            if (da.size() != db.size()) return da.size() < db.size();
            if (da != db) return da < db;
            i = ie;
            j = je;
        } else {
            if (a[i] != b[j]) return static_cast<unsigned char>(a[i]) < static_cast<unsigned char>(b[j]);
            ++i;
            ++j;
        }
    }
    return a.size() - i < b.size() - j;
}

namespace {

std::string time_text(double t) {
    char b[32];
    std::snprintf(b, sizeof b, "%.9g", t);
    return b;
}

// Frames are placed by the steps' times, so where the files give them they must be finite and
// increase from step to step, as a .pvd's must (its reader sorts them and refuses two alike):
// NetCDF and HDF5 time coordinates, BOV TIME and files of one series alike. A step without a
// time is not compared.
void require_increasing_times(const std::vector<described>& steps) {
    std::optional<std::size_t> last;
    for (std::size_t i = 0; i < steps.size(); ++i) {
        const auto& t = steps[i].file.time;
        if (!t) continue;
        const std::string file = steps[i].file.source.string();
        if (!std::isfinite(*t))
            throw error(file + ": step " + std::to_string(i) + " has the time " + time_text(*t) +
                        ": a series' times must be finite");
        if (last && !(*t > *steps[*last].file.time)) {
            const auto& p = steps[*last].file;
            throw error(file + ": step " + std::to_string(i) + " has the time " + time_text(*t) + ", not after step " +
                        std::to_string(*last) + "'s " + time_text(*p.time) +
                        (p.source == steps[i].file.source ? "" : " (" + p.source.string() + ")") +
                        ": a series' times must increase");
        }
        last = i;
    }
}

std::vector<fs::path> expand(const std::vector<std::string>& inputs, std::optional<fs::path>& bricked_index) {
    std::vector<fs::path> files;
    for (const auto& in : inputs) {
        std::error_code ec;
        if (fs::is_directory(in, ec)) {
            if (fs::exists(fs::path(in) / bricked_index_name)) {
                bricked_index = fs::path(in) / bricked_index_name;
                continue;
            }
            // readdir, not std::filesystem::directory_iterator, whose increment allocates inside
            // noexcept code (a failed allocation there is std::terminate: common/list_dir.hpp).
            const fs::path dir(in);
            if (!for_each_name(dir, [&](std::string_view name) {
                    fs::path p = dir / name;
                    if (!reader_for(p)) return;
                    // A step that is a directory or a FIFO must not vanish from the series unsaid.
                    require_regular_file(p, "a volume file");
                    files.push_back(std::move(p));
                }))
                throw error(in + ": cannot list (" + std::strerror(errno) + ")");
        } else if (in.find_first_of("*?[") != std::string::npos) {
            glob_t g{};
            const int rc = glob(in.c_str(), 0, nullptr, &g);
            if (rc == 0)
                for (std::size_t i = 0; i < g.gl_pathc; ++i) files.emplace_back(g.gl_pathv[i]);
            globfree(&g);
            if (rc != 0 && rc != GLOB_NOMATCH) throw error(in + ": glob failed");
        } else if (fs::path(in).filename() == bricked_index_name) {
            bricked_index = in;
        } else {
            if (!fs::exists(in, ec)) throw error(in + ": no such file or directory");
            files.emplace_back(in);
        }
    }
    return files;
}

}  // namespace

series open_series(const std::vector<std::string>& inputs, const raw_options& raw) {
    if (inputs.empty()) throw error("no input: give a directory, a glob pattern or files");
    std::optional<fs::path> bricked_index;
    std::vector<fs::path> files = expand(inputs, bricked_index);
    if (bricked_index) {
        if (!files.empty()) throw error(bricked_index->string() + ": a bricked store cannot be mixed with other inputs");
        refuse_variable(*bricked_index, "a bricked store", raw);
        return open_bricked_store(*bricked_index);
    }
    std::sort(files.begin(), files.end());
    files.erase(std::unique(files.begin(), files.end()), files.end());
    // Each file's reader from the format table; a file of no format is named before any is read.
    std::vector<std::pair<fs::path, const format_reader*>> readers;
    for (const auto& f : files) {
        const format_reader* r = reader_for(f);
        if (!r) throw error(f.string() + ": not a volume file (expected " + format_suffixes(" or ") + ")");
        // A collection orders its steps by their times; it is the whole input.
        if (r->collection && files.size() > 1)
            throw error(f.string() + ": a collection (.pvd, .series) must be the only input; it orders its steps by time");
        readers.emplace_back(f, r);
    }
    // Headers first: a data file that a header of the inputs names (a .nhdr's .raw) is that
    // header's step, not a step of its own.
    std::vector<described> steps;
    std::set<fs::path> data_files;
    bool collection = false;
    for (const auto& [f, r] : readers) {
        if (r->data_only) continue;
        for (auto& d : r->describe(f, raw)) {
            if (d.file.data != d.file.source) data_files.insert(fs::weakly_canonical(d.file.data));
            steps.push_back(std::move(d));
        }
        collection = collection || r->collection;
    }
    for (const auto& [f, r] : readers)
        if (r->data_only && !data_files.count(fs::weakly_canonical(f)))
            for (auto& d : r->describe(f, raw)) steps.push_back(std::move(d));
    if (steps.empty()) {
        std::string what;
        for (const auto& i : inputs) what += (what.empty() ? "" : " ") + i;
        throw error(what + ": no volume files found (" + format_suffixes() + ")");
    }
    // Natural order of the file names; the steps of one file keep their order (stable).
    if (!collection)
        std::stable_sort(steps.begin(), steps.end(), [](const described& a, const described& b) {
            return natural_less(a.file.source.filename().string(), b.file.source.filename().string());
        });
    require_increasing_times(steps);
    series s;
    s.dims = steps[0].dims;
    s.type = steps[0].type;
    s.spacing = steps[0].spacing;
    s.origin = steps[0].origin;
    s.format = steps[0].format;
    s.variable = steps[0].variable;
    s.time_units = steps[0].time_units;
    s.units = steps[0].units;
    bool all_ranges = true;
    value_range r{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
    for (std::size_t i = 0; i < steps.size(); ++i) {
        const auto& d = steps[i];
        if (d.dims != s.dims || d.type != s.type)
            throw error("step " + std::to_string(i) + " (" + d.file.source.string() + ") is " + dims_text(d.dims) + " " +
                        std::string(scalar_name(d.type)) + ", but the first step (" + steps[0].file.source.string() +
                        ") is " + dims_text(s.dims) + " " + std::string(scalar_name(s.type)));
        if (d.file.header_range) {
            r.lo = std::min(r.lo, d.file.header_range->lo);
            r.hi = std::max(r.hi, d.file.header_range->hi);
        } else {
            all_ranges = false;
        }
        s.steps.push_back(d.file);
    }
    if (all_ranges) s.header_range = r;
    // A step larger than the machine's memory can never be read; refuse it before anything
    // allocates it (the header limit, max_step_bytes, is far above most machines).
    const std::uint64_t memory = usable_memory_bytes();
    if (s.voxel_bytes() > memory)
        throw error(steps[0].file.source.string() + ": a " + dims_text(s.dims) + " " + std::string(scalar_name(s.type)) +
                    " step needs " + std::to_string(s.voxel_bytes()) + " bytes, more than this machine's " +
                    std::to_string(memory) + " bytes of memory");
    return s;
}

namespace {
template <class T>
void scan_typed(std::span<const std::byte> v, double& lo, double& hi) {
    const std::size_t n = v.size() / sizeof(T);
    T mn = std::numeric_limits<T>::max(), mx = std::numeric_limits<T>::lowest();
    bool any = false;
    for (std::size_t i = 0; i < n; ++i) {
        T x;
        std::memcpy(&x, v.data() + i * sizeof(T), sizeof(T));
        if constexpr (std::is_floating_point_v<T>)
            if (!std::isfinite(x)) continue;
        mn = std::min(mn, x);
        mx = std::max(mx, x);
        any = true;
    }
    if (any) {
        lo = std::min(lo, static_cast<double>(mn));
        hi = std::max(hi, static_cast<double>(mx));
    }
}
}  // namespace

value_range scan_range(std::span<const std::byte> voxels, scalar_type type) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    visit_scalar(type, [&](auto v) { scan_typed<decltype(v)>(voxels, lo, hi); });
    if (!(lo <= hi)) return {0.0, 1.0};  // no finite value at all
    return {lo, hi};
}


}  // namespace tvvr
