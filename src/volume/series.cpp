// Series discovery and step decoding; see series.hpp for the rules.
#include "volume/series.hpp"

#include <glob.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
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

bool volume_extension(const fs::path& p) {
    const auto e = p.extension().string();
    const auto name = p.filename().string();
    if (name.size() > 7 && name.ends_with(".series")) return true;
    for (const char* x : {".nrrd", ".nhdr", ".raw", ".vti", ".pvd", ".vtk", ".bov", ".nc", ".nc4", ".cdf", ".h5", ".hdf5", ".he5"})
        if (e == x) return true;
    return false;
}

// Where the data start after skipping `lines` lines of `path` from `from`: just past the
// lines-th newline. A file that ends first is an error (never a wrapped offset).
std::uint64_t skip_lines(const fs::path& path, std::uint64_t from, std::int64_t lines) {
    if (lines == 0) return from;
    std::ifstream in(path, std::ios::binary);
    if (!in) throw error(path.string() + ": cannot open");
    in.seekg(static_cast<std::streamoff>(from));
    std::uint64_t pos = from;
    std::int64_t seen = 0;
    char buf[4096];
    while (seen < lines && in) {
        in.read(buf, sizeof buf);
        const auto got = static_cast<std::size_t>(in.gcount());
        for (std::size_t i = 0; i < got; ++i)
            if (buf[i] == '\n' && ++seen == lines) {
                pos += i + 1;
                return pos;
            }
        pos += got;
    }
    if (in.bad()) throw error(path.string() + ": cannot read");
    throw error(path.string() + ": field 'line skip': the file has fewer than " + std::to_string(lines) + " lines (" +
                std::to_string(seen) + " after offset " + std::to_string(from) + ")");
}

}  // namespace

std::string dims_text(dims3 d) {
    return std::to_string(d.x) + "x" + std::to_string(d.y) + "x" + std::to_string(d.z);
}

std::uint64_t file_size_of(const fs::path& p) {
    require_regular_file(p, "a data file");
    std::error_code ec;
    const auto n = fs::file_size(p, ec);
    if (ec) throw error(p.string() + ": cannot open (" + ec.message() + ")");
    return n;
}

void require_bytes(const fs::path& data, std::uint64_t offset, std::uint64_t length, const std::string& who) {
    const std::uint64_t size = file_size_of(data);
    const auto end = checked_add(offset, length);
    if (!end || *end > size)
        throw error(data.string() + ": has " + std::to_string(size) + " bytes, but " + who + " needs " +
                    std::to_string(length) + " bytes from offset " + std::to_string(offset));
}

std::vector<described> describe_nrrd(const fs::path& path, const raw_options& opt) {
    const nrrd_header h = read_nrrd_header(path);
    if (h.dimension == 4 && !h.time_kind && !opt.time_axis)
        throw error(path.string() + ": field 'kinds': a 4-D volume needs 'time' as the kind of its last axis "
                    "(or --time-axis)");
    described d;
    d.format = h.dimension == 4 ? "NRRD (4-D, time last)" : "NRRD";
    d.dims = h.dims;
    d.type = h.type;
    d.spacing = h.spacing;
    d.origin = h.origin;
    step_file& f = d.file;
    f.source = path;
    f.stored = h.type;
    f.enc = h.enc;
    f.big_endian = h.big_endian;
    if (h.min && h.max && std::isfinite(*h.min) && std::isfinite(*h.max)) f.header_range = value_range{*h.min, *h.max};
    if (h.data_file.empty()) {
        f.data = path;
    } else {
        fs::path df = h.data_file;
        f.data = df.is_absolute() ? df : path.parent_path() / df;
    }
    const std::uint64_t size = file_size_of(f.data);
    std::uint64_t start = skip_lines(f.data, h.header_bytes, h.line_skip);
    const std::uint64_t voxels = h.voxel_bytes() * static_cast<std::uint64_t>(h.time_steps);
    if (h.enc == encoding::raw) {
        if (h.byte_skip == -1) {
            if (size < voxels) start = size + 1;  // reported as short below
            else start = size - voxels;
        } else {
            const auto skipped = checked_add(start, static_cast<std::uint64_t>(h.byte_skip));
            if (!skipped)
                throw error(path.string() + ": field 'byte skip': " + std::to_string(h.byte_skip) + " from offset " +
                            std::to_string(start) + " overflows 64 bits");
            start = *skipped;  // past the end: reported as short below
        }
        f.offset = start;
        f.length = h.voxel_bytes();
        auto end = checked_add(start, voxels);
        if (!end || *end > size)
            throw error(f.data.string() + ": has " + std::to_string(size) + " bytes, but " + path.string() +
                        " needs " + std::to_string(voxels) + " bytes of voxels from offset " + std::to_string(start));
        // Bytes past the voxels mean the sizes or the type are wrong (byte skip -1 reads the
        // last bytes, so only there may the file hold more).
        if (h.byte_skip != -1 && *end < size)
            throw error(f.data.string() + ": has " + std::to_string(size) + " bytes, " + std::to_string(size - *end) +
                        " more than the " + std::to_string(voxels) + " bytes of voxels from offset " + std::to_string(start) +
                        " that " + path.string() + " describes (are its sizes and type right?)");
    } else {
        if (start >= size) throw error(f.data.string() + ": no gzip data after offset " + std::to_string(start));
        f.offset = start;
        f.length = size - start;
        f.skip_decoded = static_cast<std::uint64_t>(h.byte_skip);
    }
    std::vector<described> out;
    for (std::int64_t t = 0; t < h.time_steps; ++t) {
        described e = d;
        if (h.dimension == 4) {
            // Raw: step t is its own range. Gzip: the stream is read whole and step t's bytes
            // are skipped to (a gzip stream cannot be entered in the middle).
            if (h.enc == encoding::raw) e.file.offset = start + static_cast<std::uint64_t>(t) * h.voxel_bytes();
            else e.file.skip_decoded += static_cast<std::uint64_t>(t) * h.voxel_bytes();
            e.file.time_index = t;
            if (h.time_spacing) e.file.time = h.time_origin + static_cast<double>(t) * *h.time_spacing;
        }
        out.push_back(std::move(e));
    }
    return out;
}

described describe_raw(const fs::path& path, const raw_options& raw) {
    described d;
    d.format = "raw";
    auto named = parse_raw_name(path.filename().string());
    if (raw.dims) d.dims = *raw.dims;
    else if (named) d.dims = named->dims;
    if (raw.type) d.type = *raw.type;
    else if (named) d.type = named->type;
    if ((!raw.dims && !named) || (!raw.type && !named)) {
        const std::string problem = raw_name_problem(path.filename().string());
        if (!problem.empty()) throw error(path.string() + ": " + problem + "; or pass --dims and --type");
        throw error(path.string() + ": a raw file needs its sizes and type: name it like skull_256x256x256_uint8.raw "
                    "or pass --dims and --type");
    }
    d.file.source = d.file.data = path;
    d.file.stored = d.type;
    d.file.big_endian = raw.big_endian;
    d.file.length = static_cast<std::uint64_t>(d.dims.count()) * scalar_size(d.type);
    const auto size = file_size_of(path);
    if (size != d.file.length)  // longer is as wrong as shorter: the sizes or the type do not fit
        throw error(path.string() + ": has " + std::to_string(size) + " bytes, a " + dims_text(d.dims) + " " +
                    std::string(scalar_name(d.type)) + " volume needs " + std::to_string(d.file.length));
    return d;
}

namespace {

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
                    if (!volume_extension(p)) return;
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
        return open_bricked_store(*bricked_index);
    }
    std::sort(files.begin(), files.end());
    files.erase(std::unique(files.begin(), files.end()), files.end());
    std::vector<described> steps;
    std::set<fs::path> data_files;  // named by a detached header: not steps of their own
    for (const auto& f : files) {
        const auto ext = f.extension().string();
        if (ext == ".nhdr" || ext == ".nrrd") {
            for (auto& d : describe_nrrd(f, raw)) steps.push_back(std::move(d));
            if (steps.back().file.data != f) data_files.insert(fs::weakly_canonical(steps.back().file.data));
        }
    }
    // A collection orders its steps by their times; it is the whole input.
    bool collection = false;
    for (const auto& f : files) {
        const auto ext = f.extension().string();
        const auto name = f.filename().string();
        auto add = [&](std::vector<described> v) {
            for (auto& d : v) steps.push_back(std::move(d));
        };
        if (ext == ".nhdr" || ext == ".nrrd") continue;
        if (ext == ".raw") {
            if (!data_files.count(fs::weakly_canonical(f))) steps.push_back(describe_raw(f, raw));
        } else if (ext == ".vti") {
            steps.push_back(describe_vti(f, raw));
        } else if (ext == ".pvd" || (name.size() > 7 && name.ends_with(".series"))) {
            if (files.size() > 1)
                throw error(f.string() + ": a collection (.pvd, .series) must be the only input; it orders its steps by time");
            add(describe_collection(f, raw));
            collection = true;
        } else if (ext == ".vtk") {
            add(describe_legacy_vtk(f, raw));
        } else if (ext == ".bov") {
            add(describe_bov(f, raw));
        } else if (ext == ".nc" || ext == ".nc4" || ext == ".cdf") {
            add(describe_netcdf(f, raw));
        } else if (ext == ".h5" || ext == ".hdf5" || ext == ".he5") {
            add(describe_hdf5(f, raw));
        } else {
            throw error(f.string() + ": not a volume file (expected .nrrd, .nhdr, .raw, .vti, .pvd, .series, .vtk, .bov, "
                        ".nc or .h5)");
        }
    }
    if (steps.empty()) {
        std::string what;
        for (const auto& i : inputs) what += (what.empty() ? "" : " ") + i;
        throw error(what + ": no volume files found (.nrrd, .nhdr, .raw, .vti, .pvd, .series, .vtk, .bov, .nc, .h5)");
    }
    // Natural order of the file names; the steps of one file keep their order (stable).
    if (!collection)
        std::stable_sort(steps.begin(), steps.end(), [](const described& a, const described& b) {
            return natural_less(a.file.source.filename().string(), b.file.source.filename().string());
        });
    series s;
    s.dims = steps[0].dims;
    s.type = steps[0].type;
    s.spacing = steps[0].spacing;
    s.origin = steps[0].origin;
    s.format = steps[0].format;
    s.variable = steps[0].variable;
    s.time_units = steps[0].time_units;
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
