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

}  // namespace tvvr
