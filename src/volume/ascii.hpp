// Whitespace-separated numbers as VTK writes them (legacy ASCII and XML `format="ascii"`).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "volume/scalar.hpp"

namespace tvvr {

// Parses the first `count` numbers of `text` into native values of `type`. Throws tvvr::error
// naming `name` for a word that is not a number, a value the type cannot hold, or fewer
// numbers than `count`.
std::vector<std::byte> parse_ascii_values(std::span<const std::byte> text, scalar_type type, std::uint64_t count,
                                          const std::string& name);

// Where the `count`-th number after `from` ends (the offset just past it), for readers that
// must step over an ASCII array to find what follows; throws when there are fewer.
std::size_t skip_ascii_values(std::span<const std::byte> text, std::size_t from, std::uint64_t count,
                              const std::string& name);

}  // namespace tvvr
