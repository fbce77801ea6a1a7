// VisIt's Brick Of Values (.bov): a text header naming a raw data file. Hand-written (the
// format is a handful of "KEY: value" lines); fuzzed by fuzz/fuzz_bov.cpp.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>

#include "volume/box.hpp"
#include "volume/scalar.hpp"

namespace tvvr {

struct bov_header {
    std::string data_file;
    dims3 dims;
    scalar_type type = scalar_type::u8;
    bool big_endian = false;
    int components = 1;
    std::uint64_t byte_offset = 0;
    std::optional<double> time;
    std::string variable;
    std::array<double, 3> origin{0, 0, 0};
    std::array<double, 3> brick_size{0, 0, 0};  // 0: not given
    bool nodal = false;                         // CENTERING: nodal (else zonal)
    std::array<double, 3> spacing() const;      // BRICK_SIZE over the cells (zonal) or the gaps (nodal)
};

// Parses a header held in `text`; throws tvvr::error naming `name` and the key. Safe on any input.
bov_header parse_bov_header(std::string_view text, const std::string& name);

}  // namespace tvvr
