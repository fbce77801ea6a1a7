// Legacy VTK STRUCTURED_POINTS; the keywords follow "VTK File Formats" (VTK User's Guide).
#include "volume/legacy_vtk.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <type_traits>

#include "common/checked.hpp"
#include "common/error.hpp"
#include "common/regular_file.hpp"
#include "volume/ascii.hpp"
#include "volume/header_lines.hpp"
#include "volume/nrrd.hpp"
#include "volume/reader.hpp"

namespace tvvr {
namespace {

std::vector<std::string> split(const std::string& s) {
    std::vector<std::string> w;
    for (const auto x : header_words(s)) w.emplace_back(x);
    return w;
}

std::string upper(const std::string& s) { return ascii_upper(s); }

template <class T>
T num(const std::string& w, const header_lines& c, const std::string& what) {
    // Through the shared parsers: whole tokens, no wrap; the line is named.
    const std::string where = c.name() + ": line " + std::to_string(c.line_no()) + ": " + what;
    if constexpr (std::is_floating_point_v<T>) {
        return static_cast<T>(header_number(w, where));
    } else {
        const std::int64_t v = header_integer(w, where);
        if (v < static_cast<std::int64_t>(std::numeric_limits<T>::min()) ||
            static_cast<std::uint64_t>(v) > static_cast<std::uint64_t>(std::numeric_limits<T>::max()) || v < 0)
            c.fail(what + ": " + w + " is out of range");
        return static_cast<T>(v);
    }
}

std::optional<scalar_type> legacy_type(const std::string& t) {
    if (t == "unsigned_char") return scalar_type::u8;
    if (t == "char" || t == "signed_char") return scalar_type::i8;
    if (t == "unsigned_short") return scalar_type::u16;
    if (t == "short") return scalar_type::i16;
    if (t == "unsigned_int") return scalar_type::u32;
    if (t == "int") return scalar_type::i32;
    if (t == "float") return scalar_type::f32;
    if (t == "double") return scalar_type::f64;
    return std::nullopt;
}

}  // namespace

legacy_vtk_layout parse_legacy_vtk(const std::function<std::vector<std::byte>(std::uint64_t, std::uint64_t)>& read,
                                   std::uint64_t size, const std::string& name) {
    // The keyword lines through the shared reader (the 1 MiB limit on the lines, not the arrays
    // between them; a byte-order mark named); the arrays are stepped over with seek().
    header_lines c(read, size, name, "a legacy VTK header");
    legacy_vtk_layout out;
    const auto magic = c.next();
    if (!magic || magic->text.rfind("# vtk DataFile Version", 0) != 0)
        throw error(name + ": not a legacy VTK file (the first line is not '# vtk DataFile Version x.y')");
    if (!c.next()) c.fail("no title line");
    const auto mode = c.next_nonblank();
    if (!mode) c.fail("no ASCII or BINARY line");
    const std::string m = upper(std::string(trim_blanks(mode->text)));
    if (m == "BINARY") out.binary = true;
    else if (m != "ASCII") c.fail("expected ASCII or BINARY, got '" + mode->text.substr(0, 40) + "'");
    const auto ds = c.next_nonblank();
    const auto dw = ds ? split(ds->text) : std::vector<std::string>{};
    if (dw.size() != 2 || upper(dw[0]) != "DATASET") c.fail("expected 'DATASET STRUCTURED_POINTS'");
    if (upper(dw[1]) != "STRUCTURED_POINTS")
        c.fail("DATASET " + dw[1] + " (only STRUCTURED_POINTS is a volume)");
    once_keys keys, array_names;  // a keyword or a point data array given twice is refused
    bool have_dims = false;
    std::uint64_t points = 0;
    int array_line = 0;  // the line that names the array (for a name given twice)
    // Steps over (or records) `count` values of `type` starting at c.pos().
    auto values = [&](const std::string& aname, const std::string& kind, scalar_type type, int comps, bool keep) {
        auto total = checked_mul(points, static_cast<std::uint64_t>(comps));
        if (!total) c.fail("array '" + aname + "' overflows");
        legacy_vtk_array a{aname, kind, type, comps, 0, 0};
        if (out.binary) {
            const auto bytes = checked_mul(*total, scalar_size(type));
            if (!bytes || *bytes > max_step_bytes) c.fail("array '" + aname + "' is too large");
            a.offset = c.pos();
            a.length = *bytes;
            const auto end = checked_add(c.pos(), *bytes);
            if (!end || *end > size)
                c.fail("array '" + aname + "' needs " + std::to_string(*bytes) + " bytes, the file holds " +
                       std::to_string(size - std::min(size, c.pos())) + " after its header (truncated?)");
            c.seek(*end);
        } else {
            const auto text = read(c.pos(), size - c.pos());
            std::size_t first = 0;
            while (first < text.size() && std::isspace(static_cast<unsigned char>(text[first]))) ++first;
            const std::size_t end = skip_ascii_values(text, 0, *total, name + ": array '" + aname + "'");
            a.offset = c.pos() + first;
            a.length = end - first;
            int newlines = 0;
            for (std::size_t i = 0; i < end; ++i) newlines += text[i] == std::byte{'\n'};
            c.seek(c.pos() + end, newlines);
        }
        if (keep) {
            array_names.once(aname, array_line, name + ": array '" + aname + "'");
            out.arrays.push_back(a);
        }
    };
    auto type_of = [&](const std::string& t, const std::string& aname) {
        const auto ty = legacy_type(t);
        if (!ty) c.fail("array '" + aname + "': type '" + t + "' (unsigned_char..int, float and double are read)");
        return *ty;
    };
    bool in_points = false;
    while (const auto l = c.next_nonblank()) {
        const auto w = split(l->text);
        const std::string k = upper(w[0]);
        array_line = l->number;
        // SPACING and ASPECT_RATIO are one keyword (the older name of SPACING).
        if (k == "DIMENSIONS" || k == "SPACING" || k == "ASPECT_RATIO" || k == "ORIGIN" || k == "POINT_DATA")
            keys.once(k == "ASPECT_RATIO" ? "SPACING" : k, l->number, name + ": " + k);
        if (k == "DIMENSIONS" || k == "SPACING" || k == "ASPECT_RATIO" || k == "ORIGIN") {
            if (w.size() != 4) c.fail(k + ": expected 3 values");
            if (k == "DIMENSIONS") {
                std::int64_t d[3];
                for (int a = 0; a < 3; ++a) {
                    d[a] = num<std::int64_t>(w[static_cast<std::size_t>(a + 1)], c, k);
                    if (d[a] < 1 || d[a] > (std::int64_t{1} << 31)) c.fail("DIMENSIONS: every size must be 1..2^31");
                }
                out.dims = {d[0], d[1], d[2]};
                checked_step_bytes(out.dims, 1, name + ": line " + std::to_string(l->number) + ": DIMENSIONS");
                have_dims = true;
            } else {
                auto& dst = k == "ORIGIN" ? out.origin : out.spacing;
                for (std::size_t a = 0; a < 3; ++a) dst[a] = num<double>(w[a + 1], c, k);
                if (k == "ORIGIN")
                    for (std::size_t a = 0; a < 3; ++a)
                        if (!std::isfinite(dst[a])) c.fail("ORIGIN: '" + w[a + 1].substr(0, 40) + "' is not finite");
                if (k != "ORIGIN")
                    for (auto& s : dst) s = std::abs(s) > 0 && std::isfinite(s) ? std::abs(s) : 1.0;
            }
        } else if (k == "POINT_DATA") {
            if (!have_dims) c.fail("POINT_DATA before DIMENSIONS");
            if (w.size() != 2) c.fail("POINT_DATA: expected a count");
            points = num<std::uint64_t>(w[1], c, k);
            if (points != static_cast<std::uint64_t>(out.dims.count()))
                c.fail("POINT_DATA " + w[1] + ", but DIMENSIONS give " + std::to_string(out.dims.count()) + " points");
            in_points = true;
        } else if (k == "CELL_DATA") {
            break;  // cell arrays are not volumes of points; nothing after them is read
        } else if (k == "SCALARS") {
            if (!in_points) c.fail("SCALARS outside POINT_DATA");
            if (w.size() < 3 || w.size() > 4) c.fail("SCALARS: expected 'SCALARS name type [components]'");
            const int comps = w.size() == 4 ? num<int>(w[3], c, k) : 1;
            if (comps < 1 || comps > 4) c.fail("SCALARS: 1 to 4 components, got " + std::to_string(comps));
            const auto ty = type_of(w[2], w[1]);
            const auto lut = c.next_nonblank();
            if (!lut || upper(split(lut->text)[0]) != "LOOKUP_TABLE") c.fail("SCALARS " + w[1] + ": expected LOOKUP_TABLE");
            values(w[1], k, ty, comps, true);
        } else if (k == "VECTORS" || k == "NORMALS" || k == "TENSORS") {
            if (!in_points) c.fail(k + " outside POINT_DATA");
            if (w.size() != 3) c.fail(k + ": expected '" + k + " name type'");
            values(w[1], k, type_of(w[2], w[1]), k == "TENSORS" ? 9 : 3, true);
        } else if (k == "FIELD") {
            if (w.size() != 3) c.fail("FIELD: expected 'FIELD name count'");
            const int n = num<int>(w[2], c, k);
            if (n < 0 || n > 1024) c.fail("FIELD: count " + w[2]);
            for (int i = 0; i < n; ++i) {
                const auto fl = c.next_nonblank();
                const auto fw = fl ? split(fl->text) : std::vector<std::string>{};
                if (fl) array_line = fl->number;
                if (fw.size() != 4) c.fail("FIELD array: expected 'name components tuples type'");
                const int comps = num<int>(fw[1], c, "FIELD array");
                const auto tuples = num<std::uint64_t>(fw[2], c, "FIELD array");
                if (comps < 1 || comps > 64) c.fail("FIELD array " + fw[0] + ": components " + fw[1]);
                const std::uint64_t saved = points;
                // Field arrays of one tuple per point can be volumes; others are stepped over.
                points = tuples;
                values(fw[0], "FIELD", type_of(fw[3], fw[0]), comps, in_points && tuples == saved);
                points = saved;
            }
        } else if (k == "COLOR_SCALARS") {
            // VTK writes unsigned char scalars this way: bytes in BINARY files, floats in [0, 1] in ASCII.
            if (!in_points) c.fail("COLOR_SCALARS outside POINT_DATA");
            if (w.size() != 3) c.fail("COLOR_SCALARS: expected 'COLOR_SCALARS name components'");
            const int comps = num<int>(w[2], c, k);
            if (comps < 1 || comps > 4) c.fail("COLOR_SCALARS: 1 to 4 components, got " + w[2]);
            values(w[1], k, out.binary ? scalar_type::u8 : scalar_type::f32, comps, true);
        } else if (k == "LOOKUP_TABLE" || k == "TEXTURE_COORDINATES") {
            c.fail(k + " arrays are not read (SCALARS, COLOR_SCALARS, VECTORS, NORMALS, TENSORS and FIELD are)");
        } else if (k == "METADATA") {
            while (auto ml = c.next())  // until a blank line
                if (trim_blanks(ml->text).empty()) break;
        } else {
            c.fail("unexpected '" + w[0].substr(0, 40) + "'");
        }
    }
    if (!have_dims) throw error(name + ": no DIMENSIONS");
    if (out.arrays.empty()) throw error(name + ": no point data arrays");
    return out;
}

// The fuzz target builds the parser alone (TVVR_PARSER_ONLY): the reader needs the rest of volume/.
#ifndef TVVR_PARSER_ONLY
std::vector<described> describe_legacy_vtk(const std::filesystem::path& path, const raw_options& opt) {
    require_regular_file(path, "a legacy VTK file");
    const std::uint64_t size = file_size_of(path);
    std::ifstream in(path, std::ios::binary);
    if (!in) throw error(path.string() + ": cannot open");
    auto read = [&](std::uint64_t off, std::uint64_t n) {
        std::vector<std::byte> b(static_cast<std::size_t>(std::min(n, size > off ? size - off : 0)));
        in.clear();
        in.seekg(static_cast<std::streamoff>(off));
        in.read(reinterpret_cast<char*>(b.data()), static_cast<std::streamsize>(b.size()));
        b.resize(static_cast<std::size_t>(in.gcount()));
        return b;
    };
    const auto l = parse_legacy_vtk(read, size, path.string());
    const variable_spec spec = parse_variable(opt.variable);
    const legacy_vtk_array* a = spec.name.empty() ? &l.arrays.front() : nullptr;
    std::string names;
    for (const auto& x : l.arrays) {
        names += (names.empty() ? "" : ", ") + x.name;
        if (!spec.name.empty() && x.name == spec.name) a = &x;
    }
    if (!a) throw error(path.string() + ": no point data array '" + spec.name + "' (it has: " + names + ")");
    described d;
    d.format = std::string("legacy VTK STRUCTURED_POINTS (") + (l.binary ? "BINARY" : "ASCII") + ")";
    d.dims = l.dims;
    d.spacing = l.spacing;
    d.origin = l.origin;
    d.variable = a->name;
    for (const auto& x : l.arrays) d.arrays.push_back({x.name, std::string(scalar_name(x.type)), x.components, "", "", true});
    choose_component(d, a->type, a->components, spec, path.string() + ": array '" + a->name + "'");
    step_file& f = d.file;
    f.source = f.data = path;
    f.offset = a->offset;
    f.length = a->length;
    if (l.binary) f.enc = raw_bytes{};
    else f.enc = ascii_text{};
    f.big_endian = l.binary;  // legacy binary files are big endian
    return {d};
}

#endif  // TVVR_PARSER_ONLY

}  // namespace tvvr
