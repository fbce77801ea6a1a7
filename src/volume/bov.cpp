// VisIt BOV headers; the keys and their meaning follow VisIt's BOV reader (avtBOVFileFormat).
#include "volume/bov.hpp"

#include <algorithm>
#include <charconv>
#include <fstream>
#include <vector>

#include "common/checked.hpp"
#include "common/error.hpp"
#include "common/regular_file.hpp"
#include "volume/nrrd.hpp"
#include "volume/reader.hpp"

namespace tvvr {
namespace {

std::string_view trim(std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
    return s;
}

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

std::string upper(std::string_view s) {
    std::string r(s);
    std::transform(r.begin(), r.end(), r.begin(), [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
    return r;
}

template <class T>
T number(std::string_view w, const std::string& name, const std::string& key) {
    T v{};
    auto [p, ec] = std::from_chars(w.data(), w.data() + w.size(), v);
    if (ec != std::errc{} || p != w.data() + w.size())
        throw error(name + ": " + key + ": expected a number, got '" + std::string(w.substr(0, 40)) + "'");
    return v;
}

}  // namespace

std::array<double, 3> bov_header::spacing() const {
    std::array<double, 3> s{1, 1, 1};
    const std::int64_t n[3] = {dims.x, dims.y, dims.z};
    for (std::size_t a = 0; a < 3; ++a) {
        const std::int64_t cells = nodal ? n[a] - 1 : n[a];
        if (brick_size[a] > 0 && cells > 0) s[a] = brick_size[a] / static_cast<double>(cells);
    }
    return s;
}

bov_header parse_bov_header(std::string_view text, const std::string& name) {
    bov_header h;
    bool have_file = false, have_size = false, have_format = false;
    std::size_t pos = 0;
    int line_no = 0;
    while (pos < text.size()) {
        const std::size_t nl = text.find('\n', pos);
        const std::string_view line = trim(text.substr(pos, (nl == std::string_view::npos ? text.size() : nl) - pos));
        pos = nl == std::string_view::npos ? text.size() : nl + 1;
        ++line_no;
        if (line.empty() || line.front() == '#') continue;
        const auto colon = line.find(':');
        if (colon == std::string_view::npos)
            throw error(name + ": line " + std::to_string(line_no) + ": expected 'KEY: value', got '" +
                        std::string(line.substr(0, 60)) + "'");
        const std::string key = upper(trim(line.substr(0, colon)));
        const std::string_view value = trim(line.substr(colon + 1));
        const auto w = words(value);
        auto three = [&](auto parse) {
            if (w.size() != 3) throw error(name + ": " + key + ": expected 3 values, got " + std::to_string(w.size()));
            return std::array{parse(w[0]), parse(w[1]), parse(w[2])};
        };
        if (key == "DATA_FILE") {
            if (value.empty()) throw error(name + ": DATA_FILE: empty file name");
            if (value.find('%') != std::string_view::npos)
                throw error(name + ": DATA_FILE: numbered patterns are not read; give one file per .bov");
            h.data_file = std::string(value);
            have_file = true;
        } else if (key == "DATA_SIZE") {
            const auto s = three([&](std::string_view x) { return number<std::int64_t>(x, name, key); });
            for (auto v : s)
                if (v < 1 || v > (std::int64_t{1} << 31)) throw error(name + ": DATA_SIZE: every size must be 1..2^31, got " + std::to_string(v));
            h.dims = {s[0], s[1], s[2]};
            have_size = true;
        } else if (key == "DATA_FORMAT") {
            const std::string f = upper(value);
            if (f == "BYTE" || f == "UCHAR") h.type = scalar_type::u8;
            else if (f == "SHORT") h.type = scalar_type::i16;
            else if (f == "INT") h.type = scalar_type::i32;
            else if (f == "FLOAT") h.type = scalar_type::f32;
            else if (f == "DOUBLE") h.type = scalar_type::f64;
            else throw error(name + ": DATA_FORMAT: '" + std::string(value) + "' (BYTE, SHORT, INT, FLOAT and DOUBLE are read)");
            have_format = true;
        } else if (key == "DATA_ENDIAN") {
            const std::string e = upper(value);
            if (e == "LITTLE") h.big_endian = false;
            else if (e == "BIG") h.big_endian = true;
            else throw error(name + ": DATA_ENDIAN: expected LITTLE or BIG, got '" + std::string(value) + "'");
        } else if (key == "DATA_COMPONENTS") {
            if (upper(value) == "COMPLEX") h.components = 2;
            else h.components = number<int>(value, name, key);
            if (h.components < 1 || h.components > 64) throw error(name + ": DATA_COMPONENTS: " + std::string(value));
        } else if (key == "BYTE_OFFSET") {
            h.byte_offset = number<std::uint64_t>(value, name, key);
        } else if (key == "TIME") {
            h.time = number<double>(value, name, key);
        } else if (key == "VARIABLE") {
            h.variable = std::string(value);
        } else if (key == "BRICK_ORIGIN") {
            h.origin = three([&](std::string_view x) { return number<double>(x, name, key); });
        } else if (key == "BRICK_SIZE") {
            h.brick_size = three([&](std::string_view x) { return number<double>(x, name, key); });
        } else if (key == "CENTERING") {
            const std::string c = upper(value);
            if (c == "NODAL") h.nodal = true;
            else if (c == "ZONAL") h.nodal = false;
            else throw error(name + ": CENTERING: expected zonal or nodal, got '" + std::string(value) + "'");
        } else if (key == "DIVIDE_BRICK" || key == "DATA_BRICKLETS") {
            if (upper(value) != "FALSE" && key == "DIVIDE_BRICK")
                throw error(name + ": DIVIDE_BRICK: bricked BOV files are not read");
        }
        // Other keys (DATA_BRICKLETS without DIVIDE_BRICK, comments of VisIt's own) do not
        // change how the voxels are read.
    }
    if (!have_file) throw error(name + ": DATA_FILE: missing");
    if (!have_size) throw error(name + ": DATA_SIZE: missing");
    if (!have_format) throw error(name + ": DATA_FORMAT: missing");
    auto n = checked_mul(static_cast<std::uint64_t>(h.dims.x), static_cast<std::uint64_t>(h.dims.y));
    if (n) n = checked_mul(*n, static_cast<std::uint64_t>(h.dims.z));
    if (n) n = checked_mul(*n, scalar_size(h.type) * static_cast<std::uint64_t>(h.components));
    if (!n || *n > max_step_bytes) throw error(name + ": DATA_SIZE: asks for more than " + std::to_string(max_step_bytes) + " bytes per step");
    return h;
}

// The fuzz target builds the parser alone (TVVR_PARSER_ONLY): the reader needs the rest of volume/.
#ifndef TVVR_PARSER_ONLY
std::vector<described> describe_bov(const std::filesystem::path& path, const raw_options& opt) {
    require_regular_file(path, "a BOV header");
    std::ifstream in(path, std::ios::binary);
    if (!in) throw error(path.string() + ": cannot open");
    std::string text(64 << 10, '\0');
    in.read(text.data(), static_cast<std::streamsize>(text.size()));
    text.resize(static_cast<std::size_t>(in.gcount()));
    if (text.find('\0') != std::string::npos) throw error(path.string() + ": not a BOV header (it holds binary bytes)");
    const bov_header h = parse_bov_header(text, path.string());
    described d;
    d.format = "VisIt BOV";
    d.dims = h.dims;
    d.spacing = h.spacing();
    d.origin = h.origin;
    const variable_spec spec = parse_variable(opt.variable);
    if (!spec.name.empty() && !h.variable.empty() && spec.name != h.variable)
        throw error(path.string() + ": holds the variable '" + h.variable + "', not '" + spec.name + "'");
    d.variable = h.variable;
    choose_component(d, h.type, h.components, spec, path.string());
    step_file& f = d.file;
    f.source = path;
    const std::filesystem::path df = h.data_file;
    f.data = df.is_absolute() ? df : path.parent_path() / df;
    f.big_endian = h.big_endian;
    f.offset = h.byte_offset;
    f.length = static_cast<std::uint64_t>(d.dims.count()) * scalar_size(h.type) * static_cast<std::uint64_t>(h.components);
    f.time = h.time;
    require_bytes(f.data, f.offset, f.length, path.string());
    return {d};
}

#endif  // TVVR_PARSER_ONLY

}  // namespace tvvr
