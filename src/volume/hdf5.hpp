// HDF5 (libhdf5): a 3-D dataset per file, or a 4-D one with time first. A contiguous,
// unfiltered dataset is a plain (offset, length) read per step; a chunked or filtered one is
// read whole through the I/O manager and decoded by libhdf5 from memory (a file image).
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "volume/series.hpp"

namespace tvvr {

// Reads step `f` (its dataset `f.variable`, time index `f.time_index`) from the bytes of the
// whole file, as native values of `f.stored`; `bytes` is what the step must decode to.
std::vector<std::byte> read_hdf5_image(std::span<const std::byte> file, const step_file& f, std::uint64_t bytes);

}  // namespace tvvr
