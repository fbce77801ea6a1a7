// Raw volumes: the Open SciVis naming convention, the reader of headerless files, and the
// command-line value parsers, all bounds-checked with from_chars.
#include "volume/raw.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>

#include "common/checked.hpp"
#include "common/error.hpp"
#include "volume/reader.hpp"

namespace tvvr {
namespace {

std::optional<std::int64_t> whole_int(std::string_view s) {
    std::int64_t v = 0;
    auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec != std::errc{} || p != s.data() + s.size() || s.empty()) return std::nullopt;
    return v;
}

std::optional<dims3> dims_of(std::string_view s) {
    std::int64_t v[3] = {0, 0, 0};
    int n = 0;
    while (n < 3) {
        const auto x = s.find('x');
        auto i = whole_int(s.substr(0, x));
        if (!i || *i < 1) return std::nullopt;
        v[n++] = *i;
        if (x == std::string_view::npos) break;
        s.remove_prefix(x + 1);
        if (n == 3) return std::nullopt;  // a fourth dimension
    }
    if (n == 1) return dims3{v[0], v[0], v[0]};
    if (n != 3) return std::nullopt;
    auto c = checked_mul(static_cast<std::uint64_t>(v[0]), static_cast<std::uint64_t>(v[1]));
    if (c) c = checked_mul(*c, static_cast<std::uint64_t>(v[2]));
    if (!c || *c > (std::uint64_t{1} << 40)) return std::nullopt;
    return dims3{v[0], v[1], v[2]};
}

}  // namespace

std::optional<scalar_type> parse_scalar_type(std::string_view s) {
    struct alias { std::string_view name; scalar_type t; };
    static constexpr alias table[] = {
        {"i8", scalar_type::i8},   {"int8", scalar_type::i8},     {"u8", scalar_type::u8},
        {"uint8", scalar_type::u8}, {"i16", scalar_type::i16},    {"int16", scalar_type::i16},
        {"u16", scalar_type::u16}, {"uint16", scalar_type::u16},  {"i32", scalar_type::i32},
        {"int32", scalar_type::i32}, {"u32", scalar_type::u32},   {"uint32", scalar_type::u32},
        {"f32", scalar_type::f32}, {"float", scalar_type::f32},   {"float32", scalar_type::f32},
        {"f64", scalar_type::f64}, {"double", scalar_type::f64},  {"float64", scalar_type::f64},
    };
    for (const auto& a : table)
        if (a.name == s) return a.t;
    return std::nullopt;
}

std::optional<raw_name> parse_raw_name(std::string_view filename) {
    if (filename.size() < 4 || filename.substr(filename.size() - 4) != ".raw") return std::nullopt;
    std::string_view stem = filename.substr(0, filename.size() - 4);
    const auto t = stem.rfind('_');
    if (t == std::string_view::npos) return std::nullopt;
    auto type = parse_scalar_type(stem.substr(t + 1));
    if (!type) return std::nullopt;
    stem = stem.substr(0, t);
    const auto d = stem.rfind('_');
    auto dims = dims_of(d == std::string_view::npos ? stem : stem.substr(d + 1));
    if (!dims || stem.substr(d == std::string_view::npos ? 0 : d + 1).find('x') == std::string_view::npos)
        return std::nullopt;
    return raw_name{*dims, *type};
}

std::string raw_name_problem(std::string_view filename) {
    if (parse_raw_name(filename) || filename.size() < 4 || filename.substr(filename.size() - 4) != ".raw") return {};
    std::string_view stem = filename.substr(0, filename.size() - 4);
    const auto t = stem.rfind('_');
    if (t == std::string_view::npos) return {};
    const std::string_view type = stem.substr(t + 1);
    stem = stem.substr(0, t);
    const auto d = stem.rfind('_');
    const std::string_view dims = d == std::string_view::npos ? stem : stem.substr(d + 1);
    // Only a sizes part of digits and 'x' with two x's is an attempt at the convention.
    const bool dims_shaped = !dims.empty() && dims.find_first_not_of("0123456789x") == std::string_view::npos &&
                             std::count(dims.begin(), dims.end(), 'x') == 2;
    if (!dims_shaped) return {};
    if (!dims_of(dims))
        return "the sizes " + std::string(dims) + " in the name are zero or overflow (at most 2^40 voxels)";
    if (!parse_scalar_type(type))
        return "the type '" + std::string(type) +
               "' in the name is unknown (int8, uint8, int16, uint16, int32, uint32, float32, float64)";
    return {};
}

dims3 parse_dims(std::string_view s, const std::string& what) {
    auto d = dims_of(s);
    if (!d) throw error(what + ": expected N or XxYxZ with positive sizes, got '" + std::string(s) + "'");
    return *d;
}

value_range parse_range(std::string_view s, const std::string& what) {
    const auto c = s.find(',');
    double lo = 0, hi = 0;
    auto num = [&](std::string_view w, double& v) {
        auto [p, ec] = std::from_chars(w.data(), w.data() + w.size(), v);
        return ec == std::errc{} && p == w.data() + w.size() && !w.empty();
    };
    // Syntax only: whether the numbers make a range is checked where the range is used
    // (pipeline::check_range, from make_plan).
    if (c == std::string_view::npos || !num(s.substr(0, c), lo) || !num(s.substr(c + 1), hi))
        throw error(what + ": expected lo,hi with lo < hi, got '" + std::string(s) + "'");
    return {lo, hi};
}

described describe_raw(const std::filesystem::path& path, const raw_options& raw) {
    refuse_variable(path, "a raw file", raw);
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

}  // namespace tvvr
