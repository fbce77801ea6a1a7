// Legacy VTK files (.vtk) holding STRUCTURED_POINTS, ASCII or BINARY (big endian, as VTK
// writes them). Hand-written: the header is a few keyword lines; fuzzed by fuzz/fuzz_legacy_vtk.cpp.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "volume/box.hpp"
#include "volume/scalar.hpp"

namespace tvvr {

struct legacy_vtk_array {
    std::string name;
    std::string kind;  // SCALARS, VECTORS, NORMALS, TENSORS or FIELD
    scalar_type type = scalar_type::f32;
    int components = 1;
    std::uint64_t offset = 0;  // of the first value in the file
    std::uint64_t length = 0;  // bytes (binary) or characters (ASCII) the values take
};

struct legacy_vtk_layout {
    bool binary = false;
    dims3 dims;
    std::array<double, 3> spacing{1, 1, 1}, origin{0, 0, 0};
    std::vector<legacy_vtk_array> arrays;  // point data arrays a volume can be made of
};

// `read(offset, n)` returns up to n bytes of the file at `offset` (fewer at its end); `size` is
// the file's size. Throws tvvr::error naming `name` and the line for anything malformed, any
// array that runs past the file's end, and data sets other than STRUCTURED_POINTS. Safe on
// arbitrary input.
legacy_vtk_layout parse_legacy_vtk(const std::function<std::vector<std::byte>(std::uint64_t, std::uint64_t)>& read,
                                   std::uint64_t size, const std::string& name);

}  // namespace tvvr
