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

// One file of the input, and the directory it was listed from (empty for a glob or a file named).
struct input_file {
    fs::path path;
    std::string dir;
    friend bool operator<(const input_file& a, const input_file& b) { return a.path < b.path; }
    friend bool operator==(const input_file& a, const input_file& b) { return a.path == b.path; }
};

std::vector<input_file> expand(const std::vector<std::string>& inputs, std::optional<fs::path>& bricked_index) {
    std::vector<input_file> files;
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
            std::vector<input_file> listed, collections;
            if (!for_each_name(dir, [&](std::string_view name) {
                    fs::path p = dir / name;
                    const format_reader* r = reader_for(p);
                    if (!r) return;
                    // A step that is a directory or a FIFO must not vanish from the series unsaid.
                    require_regular_file(p, "a volume file");
                    (r->collection ? collections : listed).push_back({std::move(p), in});
                }))
                throw error(in + ": cannot list (" + std::strerror(errno) + ")");
            // A directory holding a collection (ParaView writes the .pvd beside its .vti files)
            // is that collection; two of them are two series.
            std::sort(collections.begin(), collections.end());
            if (collections.size() > 1)
                throw error(in + ": holds " + std::to_string(collections.size()) + " collections (" +
                            collections[0].path.filename().string() + ", " + collections[1].path.filename().string() +
                            "): name the one to read");
            if (collections.size() == 1) listed = std::move(collections);
            files.insert(files.end(), listed.begin(), listed.end());
        } else if (in.find_first_of("*?[") != std::string::npos) {
            glob_t g{};
            const int rc = glob(in.c_str(), 0, nullptr, &g);
            if (rc == 0)
                for (std::size_t i = 0; i < g.gl_pathc; ++i) files.push_back({g.gl_pathv[i], {}});
            globfree(&g);
            if (rc != 0 && rc != GLOB_NOMATCH) throw error(in + ": glob failed");
        } else if (fs::path(in).filename() == bricked_index_name) {
            bricked_index = in;
        } else {
            if (!fs::exists(in, ec)) throw error(in + ": no such file or directory");
            files.push_back({in, {}});
        }
    }
    return files;
}

std::string number_text(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%g", v);
    return b;
}

std::string triple_text(const std::array<double, 3>& v) {
    return number_text(v[0]) + " " + number_text(v[1]) + " " + number_text(v[2]);
}

// What --spacing and --origin say, "spacing 1 1 2, origin 0 0 0"; empty without them.
std::string override_text(const raw_options& raw) {
    std::string t = raw.spacing ? "spacing " + triple_text(*raw.spacing) : "";
    if (raw.origin) t += (t.empty() ? "" : ", ") + ("origin " + triple_text(*raw.origin));
    return t;
}

}  // namespace

void check_geometry(const grid_geometry& g, dims3 dims, const std::string& where) {
    for (int a = 0; a < 3; ++a) {
        const auto i = static_cast<std::size_t>(a);
        const double sp = g.spacing[i], o = g.origin[i];
        if (!(sp >= min_spacing && sp <= max_world_coordinate))
            throw error(where + ": spacing " + triple_text(g.spacing) + ": the renderer's float coordinates hold spacings from " +
                        number_text(min_spacing) + " to " + number_text(max_world_coordinate));
        if (!(std::abs(o) <= max_world_coordinate))
            throw error(where + ": origin " + triple_text(g.origin) + ": the renderer's float coordinates hold origins within +-" +
                        number_text(max_world_coordinate));
        const double far = o + static_cast<double>(dims[a] - 1) * sp;
        if (!(std::abs(far) <= max_world_coordinate))
            throw error(where + ": origin " + triple_text(g.origin) + " and spacing " + triple_text(g.spacing) +
                        " put the last voxel at " + number_text(far) + ", beyond the +-" + number_text(max_world_coordinate) +
                        " that the renderer's float coordinates hold");
        if (!(std::abs(o) / sp <= 1e12))
            throw error(where + ": origin " + triple_text(g.origin) + " lies " + number_text(std::abs(o) / sp) +
                        " voxels from 0: beyond 1e12 a double world coordinate no longer places a voxel to a thousandth");
    }
}

series open_series(const std::vector<std::string>& inputs, const raw_options& raw) {
    if (inputs.empty()) throw error("no input: give a directory, a glob pattern or files");
    std::optional<fs::path> bricked_index;
    std::vector<input_file> files = expand(inputs, bricked_index);
    if (bricked_index) {
        if (!files.empty()) throw error(bricked_index->string() + ": a bricked store cannot be mixed with other inputs");
        refuse_variable(*bricked_index, "a bricked store", raw);
        series s = open_bricked_store(*bricked_index);
        if (raw.spacing || raw.origin) {
            if (raw.spacing) s.spacing = *raw.spacing;
            if (raw.origin) s.origin = *raw.origin;
            for (auto& g : s.step_geometry) {
                if (raw.spacing) g.spacing = *raw.spacing;
                if (raw.origin) g.origin = *raw.origin;
            }
            s.geometry_override = override_text(raw);
        }
        for (int i = 0; i < s.size(); ++i) check_geometry(s.geometry_of(i), s.dims, s.steps[static_cast<std::size_t>(i)].source.string());
        return s;
    }
    std::sort(files.begin(), files.end());
    files.erase(std::unique(files.begin(), files.end()), files.end());
    // Each file's reader from the format table; a file of no format is named before any is read.
    struct input_reader {
        fs::path path;
        const format_reader* reader;
        std::string dir;
    };
    std::vector<input_reader> readers;
    for (const auto& f : files) {
        const format_reader* r = reader_for(f.path);
        if (!r) throw error(f.path.string() + ": not a volume file (expected " + format_suffixes(" or ") + ")");
        // A collection orders its steps by their times; it is the whole input.
        if (r->collection && files.size() > 1)
            throw error(f.path.string() + ": a collection (.pvd, .series) must be the only input; it orders its steps by time");
        readers.push_back({f.path, r, f.dir});
    }
    // --on-error skip: a file that cannot be described is left out with its reason (a
    // simulation's last file, still being written, is cut short); without it the first stops.
    std::vector<std::string> skipped;
    auto describe = [&](const input_reader& in) -> std::vector<described> {
        if (!raw.skip_unreadable) return in.reader->describe(in.path, raw);
        try {
            return in.reader->describe(in.path, raw);
        } catch (const usage_error&) {
            throw;  // an option every file would refuse
        } catch (const error& e) {
            skipped.push_back(e.what());
            return {};
        }
    };
    // Headers first: a data file that a header of the inputs names (a .nhdr's .raw) is that
    // header's step, not a step of its own.
    std::vector<described> steps;
    std::set<fs::path> data_files;
    bool collection = false;
    // The first file of each format family listed from each directory: a directory holds one series.
    std::vector<std::pair<std::string, const input_reader*>> family_of_dir;
    auto note_family = [&](const input_reader& in) {
        if (in.dir.empty()) return;
        for (const auto& [dir, first] : family_of_dir)
            if (dir == in.dir && first->reader != in.reader)
                throw error(in.dir + ": holds " + std::string(first->reader->format) + " files (" +
                            first->path.filename().string() + ") and " + std::string(in.reader->format) + " files (" +
                            in.path.filename().string() + "): a series is of one format; choose one with a glob (" +
                            (fs::path(in.dir) / ("*" + first->path.extension().string())).string() + ")");
        family_of_dir.emplace_back(in.dir, &in);
    };
    for (const auto& in : readers) {
        if (in.reader->data_only) continue;
        note_family(in);
        for (auto& d : describe(in)) {
            if (d.file.data != d.file.source) data_files.insert(fs::weakly_canonical(d.file.data));
            steps.push_back(std::move(d));
        }
        collection = collection || in.reader->collection;
    }
    for (const auto& in : readers)
        if (in.reader->data_only && !data_files.count(fs::weakly_canonical(in.path))) {
            note_family(in);
            for (auto& d : describe(in)) steps.push_back(std::move(d));
        }
    // A collection's reader leaves out an entry it cannot describe in the same way.
    for (auto it = steps.begin(); it != steps.end();)
        if (!it->unreadable.empty()) {
            skipped.push_back(std::move(it->unreadable));
            it = steps.erase(it);
        } else {
            ++it;
        }
    if (steps.empty() && !skipped.empty())
        throw error(skipped.front() + (skipped.size() > 1 ? " (and " + std::to_string(skipped.size() - 1) + " more files)" : "") +
                    ": no file of the input could be opened (--on-error skip left out every one)");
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
    s.skipped_at_open = std::move(skipped);
    s.dims = steps[0].dims;
    s.type = steps[0].type;
    s.format = steps[0].format;
    s.variable = steps[0].variable;
    s.time_units = steps[0].time_units;
    s.units = steps[0].units;
    s.arrays = steps[0].arrays;
    // --spacing and --origin replace what every step's file says.
    for (auto& d : steps) {
        if (raw.spacing) d.spacing = *raw.spacing;
        if (raw.origin) d.origin = *raw.origin;
    }
    s.geometry_override = override_text(raw);
    s.spacing = steps[0].spacing;
    s.origin = steps[0].origin;
    bool all_ranges = true;
    bool same_geometry = true;
    value_range r{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
    for (std::size_t i = 0; i < steps.size(); ++i) {
        const auto& d = steps[i];
        if (d.dims != s.dims || d.type != s.type)
            throw error("step " + std::to_string(i) + " (" + d.file.source.string() + ") is " + dims_text(d.dims) + " " +
                        std::string(scalar_name(d.type)) + ", but the first step (" + steps[0].file.source.string() +
                        ") is " + dims_text(s.dims) + " " + std::string(scalar_name(s.type)));
        const grid_geometry g{d.spacing, d.origin};
        check_geometry(g, d.dims, d.file.source.string() + (raw.spacing || raw.origin ? " (with " + s.geometry_override + ")" : ""));
        same_geometry = same_geometry && g == grid_geometry{s.spacing, s.origin};
        if (d.file.header_range) {
            r.lo = std::min(r.lo, d.file.header_range->lo);
            r.hi = std::max(r.hi, d.file.header_range->hi);
        } else {
            all_ranges = false;
        }
        s.steps.push_back(d.file);
    }
    if (!same_geometry)
        for (const auto& d : steps) s.step_geometry.push_back({d.spacing, d.origin});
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

std::optional<value_range> finite_range(std::span<const std::byte> voxels, scalar_type type) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    visit_scalar(type, [&](auto v) { scan_typed<decltype(v)>(voxels, lo, hi); });
    if (!(lo <= hi)) return std::nullopt;
    return value_range{lo, hi};
}

value_range scan_range(std::span<const std::byte> voxels, scalar_type type) {
    return finite_range(voxels, type).value_or(value_range{0.0, 1.0});
}


}  // namespace tvvr
