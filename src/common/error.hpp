// The one exception type for bad input and setup failures; main() prints what() on one line.
#pragma once

#include <stdexcept>
#include <string>

namespace tvvr {

// Bad input or a failed setup step. The message names the file (or option) and the problem,
// e.g. "data/step_3.nhdr: field 'sizes': expected 3 values, got 2". Caught once, in main.
struct error : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// A command-line value that is not one its option takes (a name outside its list, text that is
// not a number or a size): a usage error like CLI11's own, status 2 with the subcommand's
// `--help` hint. A value that is well formed but does not fit the input (an L that does not
// divide P, a step too fine for this volume) stays an error, status 1.
struct usage_error : error {
    using error::error;
};

}  // namespace tvvr
