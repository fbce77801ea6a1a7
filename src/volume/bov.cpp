// VisIt BOV headers; the keys and their meaning follow VisIt's BOV reader (avtBOVFileFormat).
#include "volume/bov.hpp"

#include <cmath>
#include <vector>

#include "common/checked.hpp"
#include "common/error.hpp"
#include "volume/header_lines.hpp"
#include "volume/nrrd.hpp"
#include "volume/reader.hpp"

namespace tvvr {
namespace {

// A number of BRICK_ORIGIN, BRICK_SIZE or TIME: geometry and time must be finite.
double finite(std::string_view w, const std::string& where) {
    const double v = header_number(w, where);
    if (!std::isfinite(v)) throw error(where + ": '" + std::string(w.substr(0, 40)) + "' is not finite");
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
    header_lines lines(text, name, "a BOV header");  // the 1 MiB limit, a byte-order mark
    if (text.find('\0') != std::string_view::npos) throw error(name + ": not a BOV header (it holds binary bytes)");
    once_keys seen;
    while (const auto l = lines.next()) {
        const std::string_view line = trim_blanks(l->text);
        if (line.empty() || line.front() == '#') continue;
        const auto colon = line.find(':');
        if (colon == std::string_view::npos)
            throw error(name + ": line " + std::to_string(l->number) + ": expected 'KEY: value', got '" +
                        std::string(line.substr(0, 60)) + "'");
        const std::string key = ascii_upper(trim_blanks(line.substr(0, colon)));
        const std::string_view value = trim_blanks(line.substr(colon + 1));
        const auto w = header_words(value);
        const std::string where = name + ": " + key;
        seen.once(key, l->number, where);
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
            const auto s = three([&](std::string_view x) { return header_integer(x, where); });
            for (auto v : s)
                if (v < 1 || v > (std::int64_t{1} << 31)) throw error(name + ": DATA_SIZE: every size must be 1..2^31, got " + std::to_string(v));
            h.dims = {s[0], s[1], s[2]};
            have_size = true;
        } else if (key == "DATA_FORMAT") {
            const std::string f = ascii_upper(value);
            if (f == "BYTE" || f == "UCHAR") h.type = scalar_type::u8;
            else if (f == "SHORT") h.type = scalar_type::i16;
            else if (f == "INT") h.type = scalar_type::i32;
            else if (f == "FLOAT") h.type = scalar_type::f32;
            else if (f == "DOUBLE") h.type = scalar_type::f64;
            else throw error(name + ": DATA_FORMAT: '" + std::string(value) + "' (BYTE, SHORT, INT, FLOAT and DOUBLE are read)");
            have_format = true;
        } else if (key == "DATA_ENDIAN") {
            const std::string e = ascii_upper(value);
            if (e == "LITTLE") h.big_endian = false;
            else if (e == "BIG") h.big_endian = true;
            else throw error(name + ": DATA_ENDIAN: expected LITTLE or BIG, got '" + std::string(value) + "'");
        } else if (key == "DATA_COMPONENTS") {
            if (ascii_upper(value) == "COMPLEX") h.components = 2;
            else h.components = static_cast<int>(header_integer(value, 1, 64, where));
        } else if (key == "BYTE_OFFSET") {
            const std::int64_t off = header_integer(value, where);
            if (off < 0) throw error(where + ": must be at least 0, got " + std::to_string(off));
            h.byte_offset = static_cast<std::uint64_t>(off);
        } else if (key == "TIME") {
            h.time = finite(value, where);
        } else if (key == "VARIABLE") {
            h.variable = std::string(value);
        } else if (key == "BRICK_ORIGIN") {
            h.origin = three([&](std::string_view x) { return finite(x, where); });
        } else if (key == "BRICK_SIZE") {
            h.brick_size = three([&](std::string_view x) { return finite(x, where); });
        } else if (key == "CENTERING") {
            const std::string c = ascii_upper(value);
            if (c == "NODAL") h.nodal = true;
            else if (c == "ZONAL") h.nodal = false;
            else throw error(name + ": CENTERING: expected zonal or nodal, got '" + std::string(value) + "'");
        } else if (key == "DIVIDE_BRICK" || key == "DATA_BRICKLETS") {
            if (ascii_upper(value) != "FALSE" && key == "DIVIDE_BRICK")
                throw error(name + ": DIVIDE_BRICK: bricked BOV files are not read");
        }
        // Other keys (DATA_BRICKLETS without DIVIDE_BRICK, comments of VisIt's own) do not
        // change how the voxels are read.
    }
    if (!have_file) throw error(name + ": DATA_FILE: missing");
    if (!have_size) throw error(name + ": DATA_SIZE: missing");
    if (!have_format) throw error(name + ": DATA_FORMAT: missing");
    checked_step_bytes(h.dims, scalar_size(h.type) * static_cast<std::uint64_t>(h.components), name + ": DATA_SIZE");
    return h;
}

// The fuzz target builds the parser alone (TVVR_PARSER_ONLY): the reader needs the rest of volume/.
#ifndef TVVR_PARSER_ONLY
std::vector<described> describe_bov(const std::filesystem::path& path, const raw_options& opt) {
    // At most max_header_bytes + 1: a longer header is refused by the line reader, not cut (it
    // read 64 KiB and dropped the keys after them without a word).
    const std::string text = read_header_text(path, "a BOV header", false);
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
    d.arrays.push_back({h.variable.empty() ? "(unnamed)" : h.variable, std::string(scalar_name(h.type)), h.components, "", "", true});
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
