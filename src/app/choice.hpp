// An option whose value is one of an enum's names: parsed through the enum's own table.
#pragma once

#include <cstddef>
#include <string>

#include "common/error.hpp"
#include "common/names.hpp"

namespace tvvr::app {

// The value named `text` in `table`; tvvr::usage_error "--OPTION TEXT: expected one of a, b or c".
template <class E, std::size_t N>
E parse_choice(const enum_name<E> (&table)[N], const std::string& text, const char* option) {
    if (const auto v = value_in(table, text)) return *v;
    throw tvvr::usage_error(std::string(option) + " " + text + ": expected one of " + names_in(table));
}

// The text a table gives `e`: the default of a text option, written once (by the library).
template <class E, std::size_t N>
std::string choice_text(const enum_name<E> (&table)[N], E e) {
    return std::string(name_in(table, e));
}

// Yes/no options spelled as words.
inline constexpr enum_name<bool> on_off_names[] = {{true, "on"}, {false, "off"}};
inline constexpr enum_name<bool> on_error_names[] = {{false, "stop"}, {true, "skip"}};  // skip unreadable steps?

}  // namespace tvvr::app
