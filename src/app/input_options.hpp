// The options that say how to read INPUT (raw sizes, type, byte order, value range), shared by
// tvvr info, convert, render and demo.
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "volume/raw.hpp"
#include "volume/series.hpp"

namespace tvvr::app {

struct input_args {
    std::vector<std::string> inputs;
    std::string dims, type, range, var;
    bool big_endian = false, time_axis = false;
    std::string spacing, origin;  // --spacing X,Y,Z and --origin X,Y,Z: every step's, instead of the files'
};

// Adds INPUT (when `with_input`), --dims, --type, --big-endian, --var, --time-axis, --range,
// --spacing and --origin to `sub`.
void add_input_options(CLI::App* sub, input_args& a, bool with_input, const char* range_help);

// The raw_options the readers take; throws tvvr::error naming the option for a bad value.
raw_options parse_input_options(const input_args& a);

// Opens INPUT as `raw` says (open_series) and prints one line on stderr for each file
// --on-error skip left out when opening it.
series open_input(const input_args& a, const raw_options& raw);

}  // namespace tvvr::app
