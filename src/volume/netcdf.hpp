// NetCDF classic and netCDF-4 (libnetcdf): a 3-D variable per file, or a 4-D one with its
// unlimited (time) dimension first. libnetcdf gives no file offsets, so a step is the whole
// file, read through the I/O manager and decoded by libnetcdf from memory (nc_open_mem).
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "volume/series.hpp"

namespace tvvr {

// Reads step `f` (variable `f.variable`, time index `f.time_index`) from the bytes of the
// whole file, as native values of `f.stored`; `bytes` is what the step must decode to.
std::vector<std::byte> read_netcdf_image(std::span<const std::byte> file, const step_file& f, std::uint64_t bytes);

}  // namespace tvvr
