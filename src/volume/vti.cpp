// VTK XML ImageData (.vti): the XML is parsed with pugixml; the data array chosen becomes one
// step descriptor (inline text, or a block of the appended data), decoded by vtk_blocks.cpp.
#include <pugixml.hpp>

#include <algorithm>
#include <charconv>
#include <fstream>
#include <limits>
#include <cmath>
#include <span>
#include <sstream>

#include "common/checked.hpp"
#include "common/error.hpp"
#include "common/regular_file.hpp"
#include "volume/ascii.hpp"
#include "volume/header_lines.hpp"
#include "volume/reader.hpp"
#include "volume/vtk_blocks.hpp"
#include "volume/xml.hpp"

namespace tvvr {
namespace fs = std::filesystem;
namespace {

std::optional<scalar_type> vtk_type(std::string_view t) {
    if (t == "Int8") return scalar_type::i8;
    if (t == "UInt8") return scalar_type::u8;
    if (t == "Int16") return scalar_type::i16;
    if (t == "UInt16") return scalar_type::u16;
    if (t == "Int32") return scalar_type::i32;
    if (t == "UInt32") return scalar_type::u32;
    if (t == "Float32") return scalar_type::f32;
    if (t == "Float64") return scalar_type::f64;
    return std::nullopt;
}

// The words of an attribute (pugixml turns tabs and newlines in attributes into spaces).
std::vector<std::string_view> attribute_words(const char* text, std::size_t want, const std::string& where) {
    const auto w = header_words(text);
    if (w.size() != want)
        throw error(where + ": expected " + std::to_string(want) + " numbers, got " + std::to_string(w.size()));
    return w;
}

// `want` finite numbers (Spacing, Origin): an infinite one would reach the camera.
std::vector<double> numbers(const char* text, std::size_t want, const std::string& where) {
    std::vector<double> v;
    for (const auto x : attribute_words(text, want, where)) {
        v.push_back(header_number(x, where));
        if (!std::isfinite(v.back())) throw error(where + ": '" + std::string(x.substr(0, 40)) + "' is not finite");
    }
    return v;
}

// Extents are integers (a double cast to an integer was undefined past 2^63 and cut 11.9 to 11).
std::vector<std::int64_t> extent(const char* text, const std::string& where) {
    std::vector<std::int64_t> v;
    for (const auto x : attribute_words(text, 6, where)) v.push_back(header_integer(x, -(std::int64_t{1} << 31), std::int64_t{1} << 31, where));
    return v;
}

// An integer attribute, whole (pugixml's as_int and as_ullong read "abc" as 0, "-1" as 0 or
// 2^64 - 1 and "12abc" as 12: an appended offset of "abc" read another array's block).
std::int64_t integer_attribute(const pugi::xml_attribute& a, std::int64_t lo, std::int64_t hi, const std::string& where) {
    return header_integer(trim_blanks(a.as_string()), lo, hi, where);
}

// Reads the file up to its appended data (the XML part), or whole when there is none. An
// appended section holds raw bytes that are not XML, so only what precedes it is parsed.
struct vti_text {
    std::string xml;                 // well-formed XML (an appended section closed by us)
    std::uint64_t appended_start = 0;  // first byte after the '_' marker
    std::uint64_t appended_end = 0;    // where '</AppendedData>' starts (or the file's end)
    std::string appended_encoding;   // "raw" or "base64"; empty without appended data
};

// Where the AppendedData start tag begins in `buf`, scanning markup from `scan` (the start of the
// first construct not yet scanned whole, which it advances); npos when `buf` does not hold it
// yet. Comments, CDATA, processing instructions, declarations and attribute values are stepped
// over, so a comment that mentions `<AppendedData` is not the data.
std::size_t find_appended_tag(std::string_view buf, std::size_t& scan) {
    constexpr std::string_view tag = "<AppendedData";
    constexpr auto npos = std::string_view::npos;
    while (true) {
        const std::size_t lt = buf.find('<', scan);
        if (lt == npos) {
            scan = buf.size();
            return npos;
        }
        scan = lt;
        const std::string_view rest = buf.substr(lt);
        // Past `end` from `from`, or false when `buf` ends first (more must be read).
        auto skip_past = [&](std::string_view end, std::size_t from) {
            const std::size_t e = buf.find(end, lt + from);
            if (e == npos) return false;
            scan = e + end.size();
            return true;
        };
        if (rest.size() < tag.size() + 1) return npos;
        if (rest.starts_with("<!--")) {
            if (!skip_past("-->", 4)) return npos;
        } else if (rest.starts_with("<![CDATA[")) {
            if (!skip_past("]]>", 9)) return npos;
        } else if (rest.starts_with("<?")) {
            if (!skip_past("?>", 2)) return npos;
        } else if (rest.starts_with("<!")) {
            if (!skip_past(">", 2)) return npos;
        } else if (rest.starts_with(tag) && std::string_view(" \t\r\n/>").find(rest[tag.size()]) != npos) {
            return lt;
        } else {
            // A start or end tag: to its '>', outside quoted attribute values.
            char quote = 0;
            std::size_t i = 1;
            for (; i < rest.size(); ++i) {
                const char c = rest[i];
                if (quote) {
                    if (c == quote) quote = 0;
                } else if (c == '"' || c == '\'') {
                    quote = c;
                } else if (c == '>') {
                    break;
                }
            }
            if (i >= rest.size()) return npos;
            scan = lt + i + 1;
        }
    }
}

vti_text read_vti_text(const fs::path& path) {
    require_regular_file(path, "a VTK XML file");
    std::ifstream in(path, std::ios::binary);
    if (!in) throw error(path.string() + ": cannot open");
    const std::uint64_t size = file_size_of(path);
    vti_text t;
    std::string buf;
    constexpr std::size_t max_xml = std::size_t{256} << 20;  // XML text with inline data, at most
    char chunk[1 << 16];
    std::size_t marker = std::string::npos;
    std::size_t scan = 0;
    // Each read doubles what is held, so a construct rescanned from its start after every read
    // (a long comment or attribute) costs at most twice its length in all.
    while (in && buf.size() < max_xml) {
        const std::size_t held = buf.size();
        buf.resize(held + std::min(std::max<std::size_t>(sizeof chunk, held), max_xml - held));
        in.read(buf.data() + held, static_cast<std::streamsize>(buf.size() - held));
        buf.resize(held + static_cast<std::size_t>(in.gcount()));
        marker = find_appended_tag(buf, scan);
        if (marker != std::string::npos) break;
    }
    if (in.bad()) throw error(path.string() + ": cannot read");
    if (marker == std::string::npos) {
        if (buf.size() < size) throw error(path.string() + ": more than 256 MiB of XML before any appended data");
        t.xml = std::move(buf);
        return t;
    }
    // The AppendedData tag itself: up to its '>', then the '_' that starts the data.
    while (buf.find('>', marker) == std::string::npos && in) {
        in.read(chunk, 4096);
        buf.append(chunk, static_cast<std::size_t>(in.gcount()));
    }
    const std::size_t close = buf.find('>', marker);
    if (close == std::string::npos) throw error(path.string() + ": the AppendedData tag is not closed");
    pugi::xml_document tag;
    const std::string tag_text = buf.substr(marker, close - marker + 1) + "</AppendedData>";
    if (!tag.load_string(tag_text.c_str())) throw error(path.string() + ": malformed AppendedData tag");
    load_xml(tag, tag_text, path.string());  // an attribute given twice
    t.appended_encoding = tag.child("AppendedData").attribute("encoding").as_string("");
    if (t.appended_encoding != "raw" && t.appended_encoding != "base64")
        throw error(path.string() + ": AppendedData encoding '" + t.appended_encoding + "' (raw and base64 are read)");
    std::size_t u = close + 1;
    while (true) {
        while (u >= buf.size() && in) {
            in.read(chunk, 4096);
            buf.append(chunk, static_cast<std::size_t>(in.gcount()));
        }
        if (u >= buf.size()) throw error(path.string() + ": the appended data have no '_' marker");
        const char c = buf[u];
        if (c == '_') break;
        if (c != ' ' && c != '\n' && c != '\r' && c != '\t') throw error(path.string() + ": the appended data do not start with '_'");
        ++u;
    }
    t.appended_start = u + 1;
    t.xml = buf.substr(0, marker) + "</VTKFile>";
    // The end: the last '</AppendedData>' of the file (its tail is read, not the data).
    const std::uint64_t tail = std::min<std::uint64_t>(size, 4096);
    std::string end(tail, '\0');
    std::ifstream again(path, std::ios::binary);
    again.seekg(static_cast<std::streamoff>(size - tail));
    again.read(end.data(), static_cast<std::streamsize>(tail));
    const auto e = end.rfind("</AppendedData>");
    t.appended_end = e == std::string::npos ? size : size - tail + e;
    if (t.appended_end < t.appended_start) t.appended_end = t.appended_start;
    return t;
}

}  // namespace

described describe_vti(const fs::path& path, const raw_options& opt) {
    const std::string name = path.string();
    vti_text text = read_vti_text(path);
    pugi::xml_document doc;
    load_xml(doc, text.xml, name);
    const auto file = doc.child("VTKFile");
    if (!file) throw error(name + ": not a VTK XML file (no VTKFile element)");
    if (std::string_view(file.attribute("type").as_string()) != "ImageData")
        throw error(name + ": VTKFile type '" + file.attribute("type").as_string() + "' (only ImageData is a volume)");
    const std::string order = file.attribute("byte_order").as_string("LittleEndian");
    if (order != "LittleEndian" && order != "BigEndian") throw error(name + ": byte_order '" + order + "'");
    const std::string header = file.attribute("header_type").as_string("UInt32");
    if (header != "UInt32" && header != "UInt64") throw error(name + ": header_type '" + header + "' (UInt32 and UInt64 are)");
    const std::string compressor = file.attribute("compressor").as_string("");
    if (!compressor.empty() && compressor != "vtkZLibDataCompressor")
        throw error(name + ": compressor '" + compressor + "' (only vtkZLibDataCompressor is read)");
    const auto image = file.child("ImageData");
    if (!image) throw error(name + ": no ImageData element");
    const auto ext = extent(image.attribute("WholeExtent").as_string(), name + ": WholeExtent");
    described d;
    d.format = "VTK XML ImageData";
    std::int64_t n[3];
    for (int a = 0; a < 3; ++a) {
        n[a] = ext[static_cast<std::size_t>(2 * a + 1)] - ext[static_cast<std::size_t>(2 * a)] + 1;
        if (n[a] < 1 || n[a] > (std::int64_t{1} << 31)) throw error(name + ": WholeExtent gives a size of " + std::to_string(n[a]));
    }
    d.dims = {n[0], n[1], n[2]};
    if (image.attribute("Spacing")) {
        // Finite; 0 is "unknown" (1), a negative spacing flips the axis (its absolute value).
        const auto sp = numbers(image.attribute("Spacing").as_string(), 3, name + ": Spacing");
        for (int a = 0; a < 3; ++a) d.spacing[static_cast<std::size_t>(a)] = std::abs(sp[static_cast<std::size_t>(a)]) > 0 ? std::abs(sp[static_cast<std::size_t>(a)]) : 1.0;
    }
    if (image.attribute("Origin")) {
        const auto o = numbers(image.attribute("Origin").as_string(), 3, name + ": Origin");
        for (int a = 0; a < 3; ++a) d.origin[static_cast<std::size_t>(a)] = o[static_cast<std::size_t>(a)];
    }
    auto pieces = image.children("Piece");
    const auto count = std::distance(pieces.begin(), pieces.end());
    if (count != 1) throw error(name + ": has " + std::to_string(count) + " pieces (one piece covering WholeExtent is read)");
    const auto piece = image.child("Piece");
    if (piece.attribute("Extent") && extent(piece.attribute("Extent").as_string(), name + ": Extent") != ext)
        throw error(name + ": the piece's Extent differs from WholeExtent");
    const auto point = piece.child("PointData");
    std::vector<pugi::xml_node> arrays;
    for (auto a : point.children("DataArray")) arrays.push_back(a);
    std::string names;
    for (auto a : arrays) names += std::string(names.empty() ? "" : ", ") + a.attribute("Name").as_string();
    if (arrays.empty()) throw error(name + ": no point data arrays (cell data are not read)");
    for (auto a : arrays) {
        const std::string t = a.attribute("type").as_string();
        d.arrays.push_back({a.attribute("Name").as_string(), t, static_cast<int>(a.attribute("NumberOfComponents").as_int(1)), "", "",
                            vtk_type(t).has_value()});
    }
    const variable_spec spec = parse_variable(opt.variable);
    std::string want = spec.name;
    if (want.empty()) want = point.attribute("Scalars").as_string("");
    // Of two arrays of one name, the first (as VTK's reader and ParaView take it).
    pugi::xml_node array;
    if (want.empty()) array = arrays.front();
    for (auto a : arrays)
        if (!array && want == a.attribute("Name").as_string()) array = a;
    if (!array) throw error(name + ": no point data array '" + want + "' (it has: " + names + ")");
    const std::string aname = array.attribute("Name").as_string();
    d.variable = aname;
    const std::string where = name + ": array '" + aname + "'";
    const std::string tname = array.attribute("type").as_string();
    const auto stored = vtk_type(tname);
    if (!stored) throw error(where + ": type '" + tname + "' (Int8..UInt32, Float32 and Float64 are read; 64-bit integers are not)");
    const int components = array.attribute("NumberOfComponents")
                               ? static_cast<int>(integer_attribute(array.attribute("NumberOfComponents"), 1, 64, where + ": NumberOfComponents"))
                               : 1;
    choose_component(d, *stored, components, spec, where);
    step_file& f = d.file;
    f.source = f.data = path;
    f.big_endian = order == "BigEndian";
    const std::uint64_t stored_bytes =
        checked_step_bytes(d.dims, static_cast<std::uint64_t>(components) * scalar_size(*stored), where);
    // VTK writes RangeMin/RangeMax of the values (the magnitude for several components). Parsed
    // whole (as_double read "abc" as 0); a range that is not finite or is inverted is not used:
    // the values are scanned instead.
    if (array.attribute("RangeMin") && array.attribute("RangeMax") && (components == 1 || f.component < 0)) {
        const double lo = header_number(trim_blanks(array.attribute("RangeMin").as_string()), where + ": RangeMin");
        const double hi = header_number(trim_blanks(array.attribute("RangeMax").as_string()), where + ": RangeMax");
        if (std::isfinite(lo) && std::isfinite(hi) && lo <= hi) f.header_range = value_range{lo, hi};
    }
    vtk_block block;
    block.header_bytes = header == "UInt64" ? 8 : 4;
    block.zlib = !compressor.empty();
    const std::string fmt = array.attribute("format").as_string();
    if (fmt == "ascii" || fmt == "binary") {
        // Inline: the element's text, in place in the file. pugixml keeps its offset, but its
        // value is normalised (CRLF to LF), so the bytes as written run from there to the next
        // markup: the text holds no '<'.
        const auto pc = array.first_child();
        if (!pc || pc.type() != pugi::node_pcdata) throw error(where + ": no data in the element");
        const auto start = static_cast<std::size_t>(pc.offset_debug());
        const std::size_t end = std::min(text.xml.find('<', start), text.xml.size());
        f.offset = start;
        f.length = end - start;
        if (fmt == "ascii") {
            f.enc = ascii_text{};
            f.big_endian = false;
            // As many values as the extent and components need, no more (legacy ASCII refuses
            // the same: what follows its values must be a keyword).
            const auto values = std::as_bytes(std::span(text.xml)).subspan(start, end - start);
            const std::uint64_t count = stored_bytes / scalar_size(*stored);
            const std::size_t after = skip_ascii_values(values, 0, count, where);
            if (text.xml.find_first_not_of(" \t\r\n", start + after) < end)
                throw error(where + ": holds more ASCII values than the " + std::to_string(count) + " its extent and " +
                            std::to_string(components) + " component" + (components == 1 ? "" : "s") + " need");
        } else {
            block.base64 = true;
            f.enc = block;
        }
    } else if (fmt == "appended") {
        if (text.appended_encoding.empty()) throw error(where + ": format 'appended' but the file has no AppendedData");
        const auto off = array.attribute("offset");
        if (!off) throw error(where + ": an appended array without an offset");
        const auto rel = static_cast<std::uint64_t>(
            integer_attribute(off, 0, std::numeric_limits<std::int64_t>::max(), where + ": offset"));
        block.base64 = text.appended_encoding == "base64";
        f.enc = block;
        const auto start = checked_add(text.appended_start, rel);
        if (!start || *start > text.appended_end)
            throw error(where + ": offset " + std::to_string(rel) + " lies past the appended data");
        f.offset = *start;
        vtk_block_layout l{block.base64, block.zlib, block.header_bytes, f.big_endian};
        std::ifstream in(path, std::ios::binary);
        auto prefix = [&](std::uint64_t bytes) {
            std::vector<std::byte> b(bytes);
            in.clear();
            in.seekg(static_cast<std::streamoff>(f.offset));
            in.read(reinterpret_cast<char*>(b.data()), static_cast<std::streamsize>(bytes));
            b.resize(static_cast<std::size_t>(in.gcount()));
            return b;
        };
        f.length = vtk_block_length(prefix, text.appended_end - f.offset, l, stored_bytes, where);
    } else {
        throw error(where + ": format '" + fmt + "' (ascii, binary and appended are read)");
    }
    require_bytes(f.data, f.offset, f.length, where);
    return d;
}

}  // namespace tvvr
