// NRRD: header parsing (the field rules follow the NRRD0005 format description, teem), writing,
// gzip inflation, and the reader that turns a header into step descriptors.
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
#include "common/write_file.hpp"
#include "common/memory.hpp"
#include "volume/series.hpp"
#ifndef TVVR_PARSER_ONLY
#include "volume/reader.hpp"
#endif

namespace tvvr {
namespace {

std::string_view trim(std::string_view s) { return trim_blanks(s); }
std::string lower(std::string_view s) { return ascii_lower(s); }
std::vector<std::string_view> words(std::string_view s) { return header_words(s); }

struct field_error {
    const std::string& name;
    [[noreturn]] void operator()(std::string_view field, const std::string& what) const {
        throw error(name + ": field '" + std::string(field) + "': " + what);
    }
};

std::int64_t parse_int(std::string_view w, std::string_view field, const field_error& fail) {
    return header_integer(w, fail.name + ": field '" + std::string(field) + "'");
}

double parse_double(std::string_view w, std::string_view field, const field_error& fail) {
    if (lower(w) == "nan") return std::nan("");
    return header_number(w, fail.name + ": field '" + std::string(field) + "'");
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
    std::array<double, 3> c{};
    std::size_t n = 0;
    while (true) {
        const auto comma = in.find(',');
        const double x = parse_double(trim(in.substr(0, comma)), "space directions", fail);
        if (!std::isfinite(x)) fail("space directions", "component '" + std::string(trim(in.substr(0, comma))) + "' is not finite");
        if (n < 3) c[n] = x;
        ++n;
        if (comma == std::string_view::npos) break;
        in.remove_prefix(comma + 1);
    }
    if (n != 3) fail("space directions", "expected 3 components per vector, got " + std::to_string(n));
    // hypot, not the root of a sum of squares: (1e200,0,0) has a finite length.
    const double len = std::hypot(c[0], c[1], c[2]);
    if (!(len > 0) || !std::isfinite(len))
        fail("space directions", "vector " + std::string(w) + " has length " + (len > 0 ? "infinity" : "0") +
                                     "; an axis needs a finite, non-zero spacing");
    return len;
}

// The field's name with its spaces removed ("byte skip" and "byteskip" are one field).
std::string canonical_field(const std::string& f) {
    std::string r;
    for (char c : f)
        if (c != ' ' && c != '\t') r += c;
    return r;
}

// `data file: NAME` names one file, spaces and all. The two other forms the format has, a LIST
// and a numbered pattern (`data file: slice%03d.raw 1 100 1 [subdim]`), are refused.
bool data_file_is_pattern(std::string_view value, const std::vector<std::string_view>& w) {
    if (value.substr(0, 4) == "LIST" && (value.size() == 4 || value[4] == ' ' || value[4] == '\t')) return true;
    if (w.size() < 4 || w.size() > 5 || w[0].find('%') == std::string_view::npos) return false;
    for (std::size_t i = 1; i < w.size(); ++i) {
        std::int64_t v = 0;
        auto [p, ec] = std::from_chars(w[i].data(), w[i].data() + w[i].size(), v);
        if (ec != std::errc{} || p != w[i].data() + w[i].size()) return false;
    }
    return true;
}

}  // namespace

std::uint64_t nrrd_header::voxel_bytes() const {
    return static_cast<std::uint64_t>(dims.count()) * scalar_size(type);
}

nrrd_header parse_nrrd_header(std::string_view text, const std::string& name) {
    const field_error fail{name};
    header_lines lines(text, name, "a NRRD header");  // a byte-order mark is named here
    if (text.substr(0, 7) != "NRRD000" || text.size() < 8 || text[7] < '1' || text[7] > '9') {
        const auto first = text.substr(0, std::min(text.find('\n'), std::size_t{40}));
        throw error(name + ": not a NRRD file (the first line is '" + std::string(trim(first)) +
                    "', expected NRRD0001..NRRD0005)");
    }
    nrrd_header h;
    std::optional<std::int64_t> dimension;
    std::vector<std::int64_t> sizes;
    bool have_type = false, have_encoding = false, have_endian = false, ended = false;
    once_keys seen;  // canonical field names, to refuse a field given twice (as teem does)
    lines.next();    // the magic
    while (const auto l = lines.next()) {
        const std::string_view line = trim(l->text);
        if (line.empty()) {  // the blank line that ends the header
            ended = true;
            h.header_bytes = l->end;
            break;
        }
        h.text_end = l->end;
        if (line.front() == '#') continue;
        const auto kv = line.find(":=");
        const auto colon = line.find(": ");
        if (kv != std::string_view::npos && (colon == std::string_view::npos || kv < colon)) continue;  // key/value pair
        if (colon == std::string_view::npos)
            throw error(name + ": line " + std::to_string(l->number) + ": expected 'field: value', got '" +
                        std::string(line.substr(0, 60)) + "'");
        const std::string field = lower(line.substr(0, colon));
        const std::string_view value = trim(line.substr(colon + 2));
        auto w = words(value);
        seen.once(canonical_field(field), l->number, name + ": field '" + field + "'");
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
            if (e == "raw") h.enc = nrrd_encoding::raw;
            else if (e == "gzip" || e == "gz") h.enc = nrrd_encoding::gzip;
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
                // NaN is the format's "unknown" (1 is then assumed); a negative spacing flips an
                // axis, which does not change a voxel's size; zero and infinity are no spacing.
                if (std::isinf(s) || s == 0)
                    fail(field, "'" + std::string(w[static_cast<std::size_t>(a)]) + "' is not a spacing (finite, non-zero, or nan for unknown)");
                h.spacing[static_cast<std::size_t>(a)] = std::isnan(s) ? 1.0 : std::fabs(s);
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
                h.spacing[static_cast<std::size_t>(a)] = *n;
            }
        } else if (field == "min" || field == "max") {
            if (w.size() != 1) fail(field, "expected one number");
            const double v = parse_double(w[0], field, fail);
            if (std::isinf(v)) fail(field, "'" + std::string(w[0]) + "' is not finite");
            if (!std::isnan(v)) (field == "min" ? h.min : h.max) = v;  // nan: unknown
        } else if (field == "data file" || field == "datafile") {
            if (value.empty()) fail(field, "empty file name");
            if (data_file_is_pattern(value, w))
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
    if (h.byte_skip == -1 && h.enc != nrrd_encoding::raw) fail("byte skip", "-1 is only allowed with raw encoding");
    if (h.min && h.max && *h.min > *h.max)
        fail("min", std::to_string(*h.min) + " is above max " + std::to_string(*h.max));
    h.dims = {sizes[0], sizes[1], sizes[2]};
    h.dimension = static_cast<int>(*dimension);
    if (*dimension == 4) h.time_steps = checked_step_count(sizes[3], name + ": field 'sizes'");
    const std::uint64_t n = checked_step_bytes(h.dims, scalar_size(h.type), name + ": field 'sizes'");
    if (*dimension == 4 && !checked_mul(n, static_cast<std::uint64_t>(h.time_steps)))
        fail("sizes", "the voxel count overflows 64 bits");
    if (h.data_file.empty() && !ended)
        throw error(name + ": header names no 'data file' and has no blank line before attached data");
    if (ended) h.text_end = h.header_bytes;
    h.blank_line = ended;
    if (!h.data_file.empty()) h.header_bytes = 0;
    return h;
}

nrrd_header read_nrrd_header(const std::filesystem::path& path) {
    // The text up to its blank line, or max_header_bytes + 1 bytes: a longer header is refused by
    // the line reader (never cut: the fields past a cut would be lost without a word).
    return parse_nrrd_header(read_header_text(path, "a NRRD file", true), path.string());
}

void byte_swap(std::span<std::byte> bytes, std::size_t size) {
    if (size <= 1) return;
    for (std::size_t i = 0; i + size <= bytes.size(); i += size) std::reverse(bytes.begin() + static_cast<std::ptrdiff_t>(i), bytes.begin() + static_cast<std::ptrdiff_t>(i + size));
}

namespace {
// The magic of a gzip member (RFC 1952): what the next member of a multi-member stream starts with.
bool gzip_magic(std::span<const std::byte> in) {
    return in.size() >= 2 && in[0] == std::byte{0x1f} && in[1] == std::byte{0x8b};
}
}  // namespace

void gunzip_into(std::span<const std::byte> in, std::uint64_t skip, std::span<std::byte> out,
                 const std::string& name) {
    // Decodes as gzip(1) does: every member to its end, so that zlib checks each member's CRC32
    // and ISIZE (or a zlib stream's Adler-32); members follow one another (cat a.gz b.gz, pigz,
    // bgzip); anything past the last member, or more data than `skip + out.size()`, is an error,
    // as a raw data file longer than its header says is.
    z_stream z{};
    if (inflateInit2(&z, 15 + 32) != Z_OK) throw error(name + ": cannot start zlib");  // 15+32: gzip or zlib
    struct end_guard {
        z_stream& z;
        ~end_guard() { inflateEnd(&z); }
    } guard{z};
    std::vector<std::byte> scratch(std::size_t{1} << 16);
    const std::uint64_t want = skip + out.size();
    std::uint64_t used = 0;      // input bytes consumed
    std::uint64_t produced = 0;  // decompressed bytes, skipped ones included
    int members = 1;
    bool ended = false;  // the last member's trailer was read and checked
    while (true) {
        // Past `want` the output goes to the scratch buffer only to learn that there is more.
        const bool into_out = produced >= skip && produced < want;
        std::byte* dst = into_out ? out.data() + (produced - skip) : scratch.data();
        const std::uint64_t room = into_out ? want - produced
                                 : produced < skip ? std::min<std::uint64_t>(skip - produced, scratch.size())
                                                   : scratch.size();
        z.next_out = reinterpret_cast<Bytef*>(dst);
        z.avail_out = static_cast<uInt>(std::min<std::uint64_t>(room, 1u << 30));
        const uInt feed = static_cast<uInt>(std::min<std::uint64_t>(in.size() - used, 1u << 30));
        z.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(in.data() + used));
        z.avail_in = feed;
        const uInt before = z.avail_out;
        const int rc = inflate(&z, Z_NO_FLUSH);
        used += feed - z.avail_in;
        produced += before - z.avail_out;
        if (produced > want)
            throw error(name + ": gzip data inflate to more than the " + std::to_string(out.size()) +
                        " bytes of voxels" + (skip ? " after the byte skip" : std::string()) +
                        " (are the sizes and type right?)");
        if (rc == Z_STREAM_END) {
            const auto rest = in.subspan(used);
            ended = true;
            if (rest.empty()) break;
            if (!gzip_magic(rest))
                throw error(name + ": " + std::to_string(rest.size()) + " bytes after the end of the gzip data (member " +
                            std::to_string(members) + ")");
            if (inflateReset(&z) != Z_OK) throw error(name + ": cannot restart zlib");
            ended = false;
            ++members;
            continue;
        }
        if (rc == Z_DATA_ERROR || rc == Z_NEED_DICT || rc == Z_MEM_ERROR || rc == Z_STREAM_ERROR) {
            const std::string msg = z.msg ? z.msg : "corrupt";
            // zlib's own words say which check failed: "incorrect data check" (CRC32/Adler-32),
            // "incorrect length check" (ISIZE), or what in the deflate data is wrong.
            throw error(name + ": gzip data are corrupt (" + msg + ") after " +
                        std::to_string(produced > skip ? produced - skip : 0) + " of " + std::to_string(out.size()) +
                        " bytes");
        }
        if (rc == Z_BUF_ERROR && used == in.size() && before == z.avail_out) break;  // input ran out
    }
    if (produced < want)
        throw error(name + ": gzip data end early: got " + std::to_string(produced > skip ? produced - skip : 0) +
                    " of " + std::to_string(out.size()) + " bytes");
    if (!ended)
        throw error(name + ": gzip data end before the trailer of member " + std::to_string(members) +
                    " (its CRC32 and length cannot be checked)");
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
    if (opts.enc == nrrd_encoding::gzip) {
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
    h += std::string("encoding: ") + (opts.enc == nrrd_encoding::gzip ? "gzip" : "raw") + "\n";
    if (scalar_size(type) > 1) h += std::string("endian: ") + (opts.big_endian ? "big" : "little") + "\n";
    if (opts.range) {
        std::snprintf(sp, sizeof sp, "min: %.17g\nmax: %.17g\n", opts.range->lo, opts.range->hi);
        h += sp;
    }
    // Each file appears only complete (a temporary, then rename): a full disk or an interrupted
    // synth never leaves a truncated step that looks like a step.
    auto write_file = [](const std::filesystem::path& p, std::string_view head, std::span<const std::byte> body) {
        write_whole_file(p, {std::as_bytes(std::span(head.data(), head.size())), body});
    };
    if (opts.detached) {
        std::filesystem::path data_path = path;
        data_path.replace_extension(opts.enc == nrrd_encoding::gzip ? ".raw.gz" : ".raw");
        h += "data file: " + data_path.filename().string() + "\n";
        write_file(data_path, {}, data);
        write_file(path, h, {});
    } else {
        h += "\n";
        write_file(path, h, data);
    }
}

std::vector<std::byte> gzip_stream::decode(std::vector<std::byte> in, const step_file& f, std::uint64_t bytes) const {
    std::vector<std::byte> out;
    allocating("a step's inflated data", bytes, [&] { out.resize(bytes); });
    gunzip_into(in, skip, out, f.data.string());
    return out;
}

// The reader needs the rest of volume/; the fuzz target builds the parser alone (TVVR_PARSER_ONLY).
#ifndef TVVR_PARSER_ONLY
namespace {

// Where the data start after skipping `lines` lines of `path` from `from`: just past the
// lines-th newline. A file that ends first is an error (never a wrapped offset).
std::uint64_t skip_lines(const std::filesystem::path& path, std::uint64_t from, std::int64_t lines) {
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

std::vector<described> describe_nrrd(const std::filesystem::path& path, const raw_options& opt) {
    refuse_variable(path, "a NRRD file", opt);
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
    f.big_endian = h.big_endian;
    if (h.min && h.max && std::isfinite(*h.min) && std::isfinite(*h.max)) f.header_range = value_range{*h.min, *h.max};
    if (h.data_file.empty()) {
        f.data = path;
    } else {
        std::filesystem::path df = h.data_file;
        f.data = df.is_absolute() ? df : path.parent_path() / df;
    }
    const std::uint64_t size = file_size_of(f.data);
    std::uint64_t start = skip_lines(f.data, h.header_bytes, h.line_skip);
    const std::uint64_t voxels = h.voxel_bytes() * static_cast<std::uint64_t>(h.time_steps);
    if (h.enc == nrrd_encoding::raw) {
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
        f.enc = gzip_stream{static_cast<std::uint64_t>(h.byte_skip)};
    }
    std::vector<described> out;
    for (std::int64_t t = 0; t < h.time_steps; ++t) {
        described e = d;
        if (h.dimension == 4) {
            // Raw: step t is its own range. Gzip: the stream is read whole and step t's bytes
            // are skipped to (a gzip stream cannot be entered in the middle).
            if (h.enc == nrrd_encoding::raw) e.file.offset = start + static_cast<std::uint64_t>(t) * h.voxel_bytes();
            else std::get<gzip_stream>(e.file.enc).skip += static_cast<std::uint64_t>(t) * h.voxel_bytes();
            if (h.time_spacing) e.file.time = h.time_origin + static_cast<double>(t) * *h.time_spacing;
        }
        out.push_back(std::move(e));
    }
    return out;
}

#endif  // TVVR_PARSER_ONLY

}  // namespace tvvr
