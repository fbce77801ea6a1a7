// Frames are written as every tvvr file is: see common/write_file.hpp.
#pragma once

#include "common/write_file.hpp"

namespace tvvr::output {
using tvvr::write_bytes_checked;
using tvvr::write_via_temporary;
}  // namespace tvvr::output
