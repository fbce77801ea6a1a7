// Voxel scalar types as read from disk (the value range that maps them to the transfer function is
// common/value_range.hpp's).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace tvvr {

enum class scalar_type : std::uint8_t { i8, u8, i16, u16, i32, u32, f32, f64 };

constexpr std::size_t scalar_size(scalar_type t) {
    switch (t) {
        case scalar_type::i8:
        case scalar_type::u8: return 1;
        case scalar_type::i16:
        case scalar_type::u16: return 2;
        case scalar_type::i32:
        case scalar_type::u32:
        case scalar_type::f32: return 4;
        case scalar_type::f64: return 8;
    }
    return 0;
}

constexpr std::string_view scalar_name(scalar_type t) {
    switch (t) {
        case scalar_type::i8: return "int8";
        case scalar_type::u8: return "uint8";
        case scalar_type::i16: return "int16";
        case scalar_type::u16: return "uint16";
        case scalar_type::i32: return "int32";
        case scalar_type::u32: return "uint32";
        case scalar_type::f32: return "float";
        case scalar_type::f64: return "double";
    }
    return "?";
}

// Calls f with a value-initialized object of t's C++ type (only its type matters) and returns what
// f returns: the one switch over the types for code templated on the voxel type.
template <class F>
constexpr decltype(auto) visit_scalar(scalar_type t, F&& f) {
    switch (t) {
        case scalar_type::i8: return f(std::int8_t{});
        case scalar_type::u8: return f(std::uint8_t{});
        case scalar_type::i16: return f(std::int16_t{});
        case scalar_type::u16: return f(std::uint16_t{});
        case scalar_type::i32: return f(std::int32_t{});
        case scalar_type::u32: return f(std::uint32_t{});
        case scalar_type::f32: return f(float{});
        case scalar_type::f64: break;
    }
    return f(double{});
}

}  // namespace tvvr
