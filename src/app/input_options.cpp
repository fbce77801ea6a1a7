// Parsing of the input options, once for every subcommand that reads a series.
#include "app/input_options.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>

#include "common/error.hpp"

namespace tvvr::app {

void add_input_options(CLI::App* sub, input_args& a, bool with_input, const char* range_help) {
    if (with_input) sub->add_option("INPUT", a.inputs, "a directory, a glob pattern, or volume files")->required();
    sub->add_option("--dims", a.dims, "sizes of raw files, XxYxZ");
    sub->add_option("--type", a.type, "type of raw files (uint8, int16, float, ...)");
    sub->add_flag("--big-endian", a.big_endian, "raw files are big endian");
    sub->add_option("--range", a.range, range_help);
    sub->add_option("--var", a.var,
                    "the array, variable or dataset to render: NAME, NAME:N (component N) or NAME:magnitude "
                    "(VTK, NetCDF, HDF5 /path)");
    sub->add_flag("--time-axis", a.time_axis, "a 4-D NRRD's last axis is time even without 'kinds: ... time'");
    // Geometry: raw files have none; for the other formats these replace what the files say.
    sub->add_option("--spacing", a.spacing,
                    "voxel spacing X,Y,Z in world units, for every step (raw files: 1,1,1 without it; other formats: "
                    "instead of the files')");
    sub->add_option("--origin", a.origin,
                    "world position X,Y,Z of the first voxel, for every step (raw files: 0,0,0 without it; other formats: "
                    "instead of the files')");
}

namespace {

// "X,Y,Z", three finite numbers; throws tvvr::usage_error naming the option.
std::array<double, 3> parse_xyz(const std::string& text, const char* option) {
    std::array<double, 3> v{};
    const char* p = text.data();
    const char* end = text.data() + text.size();
    for (std::size_t i = 0; i < 3; ++i) {
        if (i > 0) {
            if (p == end || *p != ',') throw tvvr::usage_error(std::string(option) + " " + text + ": expected X,Y,Z");
            ++p;
        }
        auto [q, ec] = std::from_chars(p, end, v[i]);
        if (ec != std::errc{} || !std::isfinite(v[i]))
            throw tvvr::usage_error(std::string(option) + " " + text + ": expected X,Y,Z (three finite numbers)");
        p = q;
    }
    if (p != end) throw tvvr::usage_error(std::string(option) + " " + text + ": expected X,Y,Z");
    return v;
}

}  // namespace

series open_input(const input_args& a, const raw_options& raw) {
    series s = open_series(a.inputs, raw);
    for (const auto& why : s.skipped_at_open) std::fprintf(stderr, "tvvr: skipped at open: %s\n", why.c_str());
    return s;
}

raw_options parse_input_options(const input_args& a) {
    raw_options raw;
    if (!a.dims.empty()) raw.dims = parse_dims(a.dims, "--dims");
    if (!a.type.empty()) {
        raw.type = parse_scalar_type(a.type);
        if (!raw.type) throw tvvr::usage_error("--type: unknown type '" + a.type + "'");
    }
    raw.big_endian = a.big_endian;
    raw.variable = a.var;
    raw.time_axis = a.time_axis;
    if (!a.spacing.empty()) {
        raw.spacing = parse_xyz(a.spacing, "--spacing");
        for (double v : *raw.spacing)
            if (!(v > 0)) throw tvvr::usage_error("--spacing " + a.spacing + ": each spacing must be positive");
    }
    if (!a.origin.empty()) raw.origin = parse_xyz(a.origin, "--origin");
    // "per-step" is tvvr render's (pipeline::range_mode); the others refuse it by name.
    if (!a.range.empty() && a.range != "per-step") raw.range = parse_range(a.range, "--range");
    return raw;
}

}  // namespace tvvr::app
