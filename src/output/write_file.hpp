// Frames are written as every tvvr file is: see common/write_file.hpp.
#pragma once

#include "common/write_file.hpp"

namespace tvvr::output {
using tvvr::write_parts_to;
using tvvr::write_via_temporary;
using tvvr::write_whole_file;
}  // namespace tvvr::output
