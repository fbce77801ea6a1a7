// Text <-> enum: one table per enum, written next to the enum; parsing and printing both read it.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace tvvr {

template <class E>
struct enum_name {
    E value;
    std::string_view text;
};

// The text of `e` in `table` ("?" when the table lacks it, which a test of each table rules out).
template <class E, std::size_t N>
constexpr std::string_view name_in(const enum_name<E> (&table)[N], E e) {
    for (const auto& n : table)
        if (n.value == e) return n.text;
    return "?";
}

// The value whose text is `text`, or nothing.
template <class E, std::size_t N>
constexpr std::optional<E> value_in(const enum_name<E> (&table)[N], std::string_view text) {
    for (const auto& n : table)
        if (n.text == text) return n.value;
    return std::nullopt;
}

// "a, b or c": the valid texts, for a message.
template <class E, std::size_t N>
std::string names_in(const enum_name<E> (&table)[N]) {
    std::string out;
    for (std::size_t i = 0; i < N; ++i) {
        if (i > 0) out += i + 1 == N ? " or " : ", ";
        out += table[i].text;
    }
    return out;
}

}  // namespace tvvr
