// Parsing of the input options, once for every subcommand that reads a series.
#include "app/input_options.hpp"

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
    // "per-step" is tvvr render's (pipeline::range_mode); the others refuse it by name.
    if (!a.range.empty() && a.range != "per-step") raw.range = parse_range(a.range, "--range");
    return raw;
}

}  // namespace tvvr::app
