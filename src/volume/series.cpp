// Series discovery and step decoding; see series.hpp for the rules.
#include "volume/series.hpp"

#include <glob.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <set>

#include "common/checked.hpp"
#include "common/error.hpp"
#include "common/memory.hpp"
#include "common/regular_file.hpp"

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
    return e == ".nrrd" || e == ".nhdr" || e == ".raw";
}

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

struct described {
    step_file file;
    dims3 dims;
    scalar_type type;
    std::array<double, 3> spacing{1.0, 1.0, 1.0};
};

described describe_nrrd(const fs::path& path) {
    const nrrd_header h = read_nrrd_header(path);
    described d;
    d.dims = h.dims;
    d.type = h.type;
    d.spacing = h.spacing;
    step_file& f = d.file;
    f.source = path;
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
    const std::uint64_t voxels = h.voxel_bytes();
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
        f.length = voxels;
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
    return d;
}

described describe_raw(const fs::path& path, const raw_options& raw) {
    described d;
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
    d.file.big_endian = raw.big_endian;
    d.file.length = static_cast<std::uint64_t>(d.dims.count()) * scalar_size(d.type);
    const auto size = file_size_of(path);
    if (size != d.file.length)  // longer is as wrong as shorter: the sizes or the type do not fit
        throw error(path.string() + ": has " + std::to_string(size) + " bytes, a " + dims_text(d.dims) + " " +
                    std::string(scalar_name(d.type)) + " volume needs " + std::to_string(d.file.length));
    return d;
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
            for (const auto& e : fs::directory_iterator(in, ec))
                if (volume_extension(e.path())) {
                    // A step that is a directory or a FIFO must not vanish from the series unsaid.
                    require_regular_file(e.path(), "a volume file");
                    files.push_back(e.path());
                }
            if (ec) throw error(in + ": cannot list (" + ec.message() + ")");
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
            steps.push_back(describe_nrrd(f));
            if (steps.back().file.data != f) data_files.insert(fs::weakly_canonical(steps.back().file.data));
        }
    }
    for (const auto& f : files)
        if (f.extension() == ".raw" && !data_files.count(fs::weakly_canonical(f))) steps.push_back(describe_raw(f, raw));
        else if (f.extension() != ".raw" && f.extension() != ".nhdr" && f.extension() != ".nrrd")
            throw error(f.string() + ": not a volume file (expected .nrrd, .nhdr or .raw)");
    if (steps.empty()) {
        std::string what;
        for (const auto& i : inputs) what += (what.empty() ? "" : " ") + i;
        throw error(what + ": no volume files (.nrrd, .nhdr, .raw) found");
    }
    std::stable_sort(steps.begin(), steps.end(), [](const described& a, const described& b) {
        return natural_less(a.file.source.filename().string(), b.file.source.filename().string());
    });
    series s;
    s.dims = steps[0].dims;
    s.type = steps[0].type;
    s.spacing = steps[0].spacing;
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

std::vector<std::byte> decode_step(const series& s, int step, std::vector<std::byte> file_bytes) {
    const step_file& f = s.steps.at(static_cast<std::size_t>(step));
    if (file_bytes.size() != f.length)
        throw error(f.data.string() + ": step " + std::to_string(step) + ": got " + std::to_string(file_bytes.size()) +
                    " bytes to decode, expected " + std::to_string(f.length));
    if (s.bricked) {
        std::vector<std::byte> whole(s.voxel_bytes());
        for (int b = 0; b < s.bricked->decomp.size(); ++b) {
            const auto& e = s.bricked->bricks[static_cast<std::size_t>(b)];
            insert_box(whole, s.dims, s.type, std::span(file_bytes).subspan(e.offset, e.length), e.box,
                       s.bricked->decomp.cores[static_cast<std::size_t>(b)]);
        }
        return whole;
    }
    std::vector<std::byte> out;
    if (f.enc == encoding::gzip) {
        out.resize(s.voxel_bytes());
        gunzip_into(file_bytes, f.skip_decoded, out, f.data.string());
    } else {
        out = std::move(file_bytes);
    }
    if (f.big_endian) byte_swap(out, scalar_size(s.type));
    return out;
}

std::vector<std::byte> read_step(const series& s, int step) {
    const step_file& f = s.steps.at(static_cast<std::size_t>(step));
    std::vector<std::byte> bytes(f.length);
    std::ifstream in(f.data, std::ios::binary);
    in.seekg(static_cast<std::streamoff>(f.offset));
    in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    if (!in || static_cast<std::uint64_t>(in.gcount()) != f.length)
        throw error(f.data.string() + ": cannot read " + std::to_string(f.length) + " bytes at offset " +
                    std::to_string(f.offset));
    return decode_step(s, step, std::move(bytes));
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
    switch (type) {
        case scalar_type::i8: scan_typed<std::int8_t>(voxels, lo, hi); break;
        case scalar_type::u8: scan_typed<std::uint8_t>(voxels, lo, hi); break;
        case scalar_type::i16: scan_typed<std::int16_t>(voxels, lo, hi); break;
        case scalar_type::u16: scan_typed<std::uint16_t>(voxels, lo, hi); break;
        case scalar_type::i32: scan_typed<std::int32_t>(voxels, lo, hi); break;
        case scalar_type::u32: scan_typed<std::uint32_t>(voxels, lo, hi); break;
        case scalar_type::f32: scan_typed<float>(voxels, lo, hi); break;
        case scalar_type::f64: scan_typed<double>(voxels, lo, hi); break;
    }
    if (!(lo <= hi)) return {0.0, 1.0};  // no finite value at all
    return {lo, hi};
}

resolved_range resolve_range(const series& s, std::optional<value_range> option, bool skip_unreadable) {
    resolved_range r;
    if (option) {
        r.range = *option;
        r.source = range_source::option;
    } else if (s.header_range) {
        r.range = *s.header_range;
        r.source = range_source::header;
    } else {
        r.source = range_source::scan;
        const int n = s.size();
        for (int i : {0, n / 2, n - 1})
            if (r.scanned.empty() || r.scanned.back() != i) r.scanned.push_back(i);
        value_range acc{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
        std::vector<int> read;
        std::string last_error;
        for (int i : r.scanned) {
            std::vector<std::byte> voxels;
            try {
                voxels = read_step(s, i);
            } catch (const error& e) {
                if (!skip_unreadable) throw;
                last_error = e.what();
                continue;
            }
            const auto v = scan_range(voxels, s.type);
            acc.lo = std::min(acc.lo, v.lo);
            acc.hi = std::max(acc.hi, v.hi);
            read.push_back(i);
        }
        if (read.empty())
            throw error("the value-range scan could read none of its steps (--range lo,hi avoids the scan): " + last_error);
        r.scanned = read;
        r.range = acc;
    }
    if (!(r.range.lo < r.range.hi)) r.range.hi = r.range.lo + 1.0;
    return r;
}

const char* range_source_name(range_source r) {
    switch (r) {
        case range_source::option: return "--range";
        case range_source::header: return "headers";
        case range_source::scan: return "scan";
    }
    return "?";
}

}  // namespace tvvr
