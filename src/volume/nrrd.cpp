// NRRD parsing and writing; the field rules follow the NRRD0005 format description (teem).
#include "volume/nrrd.hpp"

#include <zlib.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <vector>

#include "common/checked.hpp"
#include "common/error.hpp"
#include "common/regular_file.hpp"

namespace tvvr {
namespace {

std::string_view trim(std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
    return s;
}

std::string lower(std::string_view s) {
    std::string r(s);
    std::transform(r.begin(), r.end(), r.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return r;
}

// Splits on spaces and tabs, dropping empty words.
std::vector<std::string_view> words(std::string_view s) {
    std::vector<std::string_view> w;
    std::size_t i = 0;
    while (i < s.size()) {
        while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
        std::size_t j = i;
        while (j < s.size() && s[j] != ' ' && s[j] != '\t') ++j;
        if (j > i) w.push_back(s.substr(i, j - i));
        i = j;
    }
    return w;
}

struct field_error {
    const std::string& name;
    [[noreturn]] void operator()(std::string_view field, const std::string& what) const {
        throw error(name + ": field '" + std::string(field) + "': " + what);
    }
};

std::int64_t parse_int(std::string_view w, std::string_view field, const field_error& fail) {
    std::int64_t v = 0;
    auto [p, ec] = std::from_chars(w.data(), w.data() + w.size(), v);
    if (ec != std::errc{} || p != w.data() + w.size())
        fail(field, "expected an integer, got '" + std::string(w) + "'");
    return v;
}

double parse_double(std::string_view w, std::string_view field, const field_error& fail) {
    const std::string l = lower(w);
    if (l == "nan") return std::nan("");
    double v = 0;
    auto [p, ec] = std::from_chars(w.data(), w.data() + w.size(), v);
    if (ec != std::errc{} || p != w.data() + w.size())
        fail(field, "expected a number, got '" + std::string(w) + "'");
    return v;
}

std::optional<scalar_type> parse_type(std::string_view v) {
    const std::string t = lower(v);
    for (const char* s : {"signed char", "int8", "int8_t"}) if (t == s) return scalar_type::i8;
    for (const char* s : {"uchar", "unsigned char", "uint8", "uint8_t"}) if (t == s) return scalar_type::u8;
    for (const char* s : {"short", "short int", "signed short", "signed short int", "int16", "int16_t"})
        if (t == s) return scalar_type::i16;
    for (const char* s : {"ushort", "unsigned short", "unsigned short int", "uint16", "uint16_t"})
        if (t == s) return scalar_type::u16;
    for (const char* s : {"int", "signed int", "int32", "int32_t"}) if (t == s) return scalar_type::i32;
    for (const char* s : {"uint", "unsigned int", "uint32", "uint32_t"}) if (t == s) return scalar_type::u32;
    if (t == "float") return scalar_type::f32;
    if (t == "double") return scalar_type::f64;
    return std::nullopt;
}

// One "(a,b,c)" vector of `space directions`, or nothing for "none"; returns its length.
std::optional<double> direction_norm(std::string_view w, const field_error& fail) {
    if (w == "none") return std::nullopt;
    if (w.size() < 2 || w.front() != '(' || w.back() != ')')
        fail("space directions", "expected a vector like (1,0,0), got '" + std::string(w) + "'");
    std::string_view in = w.substr(1, w.size() - 2);
    double sum = 0;
    int n = 0;
    while (true) {
        const auto comma = in.find(',');
        sum += std::pow(parse_double(trim(in.substr(0, comma)), "space directions", fail), 2);
        ++n;
        if (comma == std::string_view::npos) break;
        in.remove_prefix(comma + 1);
    }
    if (n != 3) fail("space directions", "expected 3 components per vector, got " + std::to_string(n));
    return std::sqrt(sum);
}

}  // namespace

std::uint64_t nrrd_header::voxel_bytes() const {
    return static_cast<std::uint64_t>(dims.count()) * scalar_size(type);
}

nrrd_header parse_nrrd_header(std::string_view text, const std::string& name) {
    const field_error fail{name};
    if (text.substr(0, 7) != "NRRD000" || text.size() < 8 || text[7] < '1' || text[7] > '9') {
        const auto first = text.substr(0, std::min(text.find('\n'), std::size_t{40}));
        throw error(name + ": not a NRRD file (the first line is '" + std::string(trim(first)) +
                    "', expected NRRD0001..NRRD0005)");
    }
    nrrd_header h;
    std::optional<std::int64_t> dimension;
    std::vector<std::int64_t> sizes;
    bool have_type = false, have_encoding = false, have_endian = false, ended = false;
    std::size_t pos = text.find('\n');
    if (pos == std::string_view::npos) pos = text.size(); else ++pos;
    int line_no = 1;
    while (pos < text.size()) {
        const std::size_t nl = text.find('\n', pos);
        const std::size_t end = nl == std::string_view::npos ? text.size() : nl;
        const std::string_view raw_line = text.substr(pos, end - pos);
        pos = nl == std::string_view::npos ? text.size() : nl + 1;
        ++line_no;
        const std::string_view line = trim(raw_line);
        if (line.empty()) {  // the blank line that ends the header
            ended = true;
            h.header_bytes = pos;
            break;
        }
        if (line.front() == '#') continue;
        const auto kv = line.find(":=");
        const auto colon = line.find(": ");
        if (kv != std::string_view::npos && (colon == std::string_view::npos || kv < colon)) continue;  // key/value pair
        if (colon == std::string_view::npos)
            throw error(name + ": line " + std::to_string(line_no) + ": expected 'field: value', got '" +
                        std::string(line.substr(0, 60)) + "'");
        const std::string field = lower(line.substr(0, colon));
        const std::string_view value = trim(line.substr(colon + 2));
        auto w = words(value);
        if (field == "dimension") {
            if (w.size() != 1) fail(field, "expected one integer");
            dimension = parse_int(w[0], field, fail);
            if (*dimension != 3 && *dimension != 4)
                fail(field, "only 3-dimensional volumes (and 4-D, time last) are supported, got " + std::to_string(*dimension));
        } else if (field == "sizes") {
            sizes.clear();
            for (auto x : w) sizes.push_back(parse_int(x, field, fail));
        } else if (field == "type") {
            auto t = parse_type(value);
            if (!t) fail(field, "unsupported type '" + std::string(value) + "'");
            h.type = *t;
            have_type = true;
        } else if (field == "encoding") {
            const std::string e = lower(value);
            if (e == "raw") h.enc = encoding::raw;
            else if (e == "gzip" || e == "gz") h.enc = encoding::gzip;
            else fail(field, "unsupported encoding '" + std::string(value) + "' (raw and gzip are)");
            have_encoding = true;
        } else if (field == "endian") {
            const std::string e = lower(value);
            if (e == "little") h.big_endian = false;
            else if (e == "big") h.big_endian = true;
            else fail(field, "expected little or big, got '" + std::string(value) + "'");
            have_endian = true;
        } else if (field == "spacings") {
            const std::size_t want = dimension.value_or(3) == 4 ? 4 : 3;
            if (w.size() != want) fail(field, "expected " + std::to_string(want) + " values, got " + std::to_string(w.size()));
            for (int a = 0; a < 3; ++a) {
                const double s = parse_double(w[static_cast<std::size_t>(a)], field, fail);
                h.spacing[static_cast<std::size_t>(a)] = std::isfinite(s) && s > 0 ? s : 1.0;
            }
            if (want == 4 && std::isfinite(parse_double(w[3], field, fail))) h.time_spacing = parse_double(w[3], field, fail);
        } else if (field == "kinds") {
            if (w.size() == 4 && lower(w[3]) == "time") h.time_kind = true;
        } else if (field == "axis mins" || field == "axismins") {
            if (w.size() == 4 && std::isfinite(parse_double(w[3], field, fail))) h.time_origin = parse_double(w[3], field, fail);
        } else if (field == "space origin") {
            if (value.size() < 2 || value.front() != '(' || value.back() != ')') fail(field, "expected a vector like (0,0,0)");
            std::string_view in = value.substr(1, value.size() - 2);
            for (std::size_t a = 0; a < 3; ++a) {
                const auto comma = in.find(',');
                if ((comma == std::string_view::npos) != (a == 2)) fail(field, "expected 3 components");
                h.origin[a] = parse_double(trim(in.substr(0, comma)), field, fail);
                if (comma != std::string_view::npos) in.remove_prefix(comma + 1);
            }
        } else if (field == "space directions") {
            // 4-D: the time axis has no direction ('none', as the 4th of 4).
            if (w.size() == 4 && dimension.value_or(3) == 4 && w[3] == "none") w.pop_back();
            if (w.size() != 3) fail(field, "expected 3 vectors, got " + std::to_string(w.size()));
            for (int a = 0; a < 3; ++a) {
                auto n = direction_norm(w[static_cast<std::size_t>(a)], fail);
                if (!n) fail(field, "'none' for a spatial axis of a 3D volume");
                h.spacing[static_cast<std::size_t>(a)] = *n > 0 ? *n : 1.0;
            }
        } else if (field == "min" || field == "max") {
            if (w.size() != 1) fail(field, "expected one number");
            (field == "min" ? h.min : h.max) = parse_double(w[0], field, fail);
        } else if (field == "data file" || field == "datafile") {
            if (value.empty()) fail(field, "empty file name");
            if (value.substr(0, 4) == "LIST" || w.size() > 1)
                fail(field, "lists and numbered patterns of data files are not supported; give one file");
            h.data_file = std::string(value);
        } else if (field == "byte skip" || field == "byteskip") {
            if (w.size() != 1) fail(field, "expected one integer");
            h.byte_skip = parse_int(w[0], field, fail);
            if (h.byte_skip < -1) fail(field, "must be -1 or at least 0, got " + std::to_string(h.byte_skip));
        } else if (field == "line skip" || field == "lineskip") {
            if (w.size() != 1) fail(field, "expected one integer");
            h.line_skip = parse_int(w[0], field, fail);
            if (h.line_skip < 0) fail(field, "must be at least 0, got " + std::to_string(h.line_skip));
        }
        // Other fields (space, kinds, centers, units, origin, labels, content...) do not affect
        // how the voxels are read and are ignored.
    }
    if (!dimension) fail("dimension", "missing");
    if (sizes.empty()) fail("sizes", "missing");
    if (sizes.size() != static_cast<std::size_t>(*dimension))
        fail("sizes", "expected " + std::to_string(*dimension) + " values, got " + std::to_string(sizes.size()));
    for (auto s : sizes)
        if (s < 1) fail("sizes", "every size must be at least 1, got " + std::to_string(s));
    if (!have_type) fail("type", "missing");
    if (!have_encoding) fail("encoding", "missing");
    if (!have_endian && scalar_size(h.type) > 1)
        fail("endian", "missing (required for " + std::string(scalar_name(h.type)) + " data)");
    if (h.byte_skip == -1 && h.enc != encoding::raw) fail("byte skip", "-1 is only allowed with raw encoding");
    h.dims = {sizes[0], sizes[1], sizes[2]};
    h.dimension = static_cast<int>(*dimension);
    if (*dimension == 4) h.time_steps = sizes[3];
    auto n = checked_mul(static_cast<std::uint64_t>(sizes[0]), static_cast<std::uint64_t>(sizes[1]));
    if (n) n = checked_mul(*n, static_cast<std::uint64_t>(sizes[2]));
    if (n) n = checked_mul(*n, scalar_size(h.type));
    if (!n) fail("sizes", "the voxel count overflows 64 bits");
    if (n && *dimension == 4 && !checked_mul(*n, static_cast<std::uint64_t>(h.time_steps)))
        fail("sizes", "the voxel count overflows 64 bits");
    if (*n > max_step_bytes)
        fail("sizes", "asks for " + std::to_string(*n) + " bytes per step, more than the limit of " +
                          std::to_string(max_step_bytes));
    if (h.data_file.empty() && !ended)
        throw error(name + ": header names no 'data file' and has no blank line before attached data");
    if (!h.data_file.empty()) h.header_bytes = 0;
    return h;
}

nrrd_header read_nrrd_header(const std::filesystem::path& path) {
    require_regular_file(path, "a NRRD file");  // a FIFO would block the open below forever
    std::ifstream in(path, std::ios::binary);
    if (!in) throw error(path.string() + ": cannot open");
    std::string text;
    constexpr std::size_t max_header = 1 << 20;
    char buf[4096];
    while (text.size() < max_header && in) {
        in.read(buf, sizeof buf);
        text.append(buf, static_cast<std::size_t>(in.gcount()));
        // stop once a blank line is in: the rest are data
        if (text.find("\n\n") != std::string::npos || text.find("\n\r\n") != std::string::npos) break;
    }
    // A failed read (EIO from /proc/self/mem, a bad disk) is not an empty header.
    if (in.bad()) throw error(path.string() + ": cannot read");
    return parse_nrrd_header(text, path.string());
}

void byte_swap(std::span<std::byte> bytes, std::size_t size) {
    if (size <= 1) return;
    for (std::size_t i = 0; i + size <= bytes.size(); i += size) std::reverse(bytes.begin() + static_cast<std::ptrdiff_t>(i), bytes.begin() + static_cast<std::ptrdiff_t>(i + size));
}

void gunzip_into(std::span<const std::byte> in, std::uint64_t skip, std::span<std::byte> out,
                 const std::string& name) {
    z_stream z{};
    if (inflateInit2(&z, 15 + 32) != Z_OK) throw error(name + ": cannot start zlib");  // 15+32: gzip or zlib
    z.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(in.data()));
    std::vector<std::byte> scratch(skip > 0 ? std::min<std::uint64_t>(skip, 1 << 20) : 0);
    std::uint64_t in_left = in.size();
    std::uint64_t produced = 0;
    const std::uint64_t want = skip + out.size();
    int rc = Z_OK;
    while (produced < want) {
        const bool skipping = produced < skip;
        std::byte* dst = skipping ? scratch.data() : out.data() + (produced - skip);
        const std::uint64_t room = skipping ? std::min<std::uint64_t>(skip - produced, scratch.size()) : want - produced;
        z.next_out = reinterpret_cast<Bytef*>(dst);
        z.avail_out = static_cast<uInt>(std::min<std::uint64_t>(room, 1u << 30));
        const uInt feed = static_cast<uInt>(std::min<std::uint64_t>(in_left, 1u << 30));
        z.avail_in = feed;
        const uInt before = z.avail_out;
        rc = inflate(&z, Z_NO_FLUSH);
        in_left -= feed - z.avail_in;
        produced += before - z.avail_out;
        if (rc == Z_STREAM_END) break;
        if (rc != Z_OK && !(rc == Z_BUF_ERROR && before != z.avail_out)) break;
    }
    inflateEnd(&z);
    if (produced < want)
        throw error(name + ": gzip data " + (rc == Z_STREAM_END || rc == Z_BUF_ERROR ? "end early" : "are corrupt") +
                    ": got " + std::to_string(produced > skip ? produced - skip : 0) + " of " +
                    std::to_string(out.size()) + " bytes");
}

void write_nrrd(const std::filesystem::path& path, dims3 dims, scalar_type type,
                std::span<const std::byte> voxels, const nrrd_write_options& opts) {
    const std::uint64_t want = static_cast<std::uint64_t>(dims.count()) * scalar_size(type);
    if (voxels.size() != want)
        throw error(path.string() + ": " + std::to_string(voxels.size()) + " bytes given for a volume of " +
                    std::to_string(want));
    std::vector<std::byte> swapped;
    std::span<const std::byte> data = voxels;
    if (opts.big_endian && scalar_size(type) > 1) {
        swapped.assign(voxels.begin(), voxels.end());
        byte_swap(swapped, scalar_size(type));
        data = swapped;
    }
    std::vector<std::byte> packed;
    if (opts.enc == encoding::gzip) {
        // deflateInit2 with 15+16 writes a gzip wrapper, as teem does
        z_stream z{};
        if (deflateInit2(&z, 1, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK)
            throw error(path.string() + ": cannot start zlib");
        packed.resize(deflateBound(&z, static_cast<uLong>(data.size())));
        z.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(data.data()));
        z.avail_in = static_cast<uInt>(data.size());
        z.next_out = reinterpret_cast<Bytef*>(packed.data());
        z.avail_out = static_cast<uInt>(packed.size());
        const int rc = deflate(&z, Z_FINISH);
        packed.resize(z.total_out);
        deflateEnd(&z);
        if (rc != Z_STREAM_END) throw error(path.string() + ": gzip compression failed");
        data = packed;
    }
    std::string h = "NRRD0005\n# written by tvvr\n";
    h += "type: " + std::string(scalar_name(type)) + "\ndimension: 3\n";
    h += "sizes: " + std::to_string(dims.x) + " " + std::to_string(dims.y) + " " + std::to_string(dims.z) + "\n";
    char sp[128];
    std::snprintf(sp, sizeof sp, "spacings: %.17g %.17g %.17g\n", opts.spacing[0], opts.spacing[1], opts.spacing[2]);
    h += sp;
    h += std::string("encoding: ") + (opts.enc == encoding::gzip ? "gzip" : "raw") + "\n";
    if (scalar_size(type) > 1) h += std::string("endian: ") + (opts.big_endian ? "big" : "little") + "\n";
    if (opts.range) {
        std::snprintf(sp, sizeof sp, "min: %.17g\nmax: %.17g\n", opts.range->lo, opts.range->hi);
        h += sp;
    }
    auto write_file = [](const std::filesystem::path& p, std::string_view head, std::span<const std::byte> body) {
        std::ofstream out(p, std::ios::binary | std::ios::trunc);
        if (!out) throw error(p.string() + ": cannot create");
        out.write(head.data(), static_cast<std::streamsize>(head.size()));
        out.write(reinterpret_cast<const char*>(body.data()), static_cast<std::streamsize>(body.size()));
        if (!out.flush()) throw error(p.string() + ": write failed");
    };
    if (opts.detached) {
        std::filesystem::path data_path = path;
        data_path.replace_extension(opts.enc == encoding::gzip ? ".raw.gz" : ".raw");
        h += "data file: " + data_path.filename().string() + "\n";
        write_file(data_path, {}, data);
        write_file(path, h, {});
    } else {
        h += "\n";
        write_file(path, h, data);
    }
}

}  // namespace tvvr
