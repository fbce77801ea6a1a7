// ASCII numbers; see ascii.hpp.
#include "volume/ascii.hpp"

#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>

#include "common/error.hpp"
#include "volume/series.hpp"

namespace tvvr {
namespace {

bool space(char c) { return c == ' ' || c == '\n' || c == '\r' || c == '\t'; }

template <class T>
void put(std::vector<std::byte>& out, std::uint64_t i, std::string_view w, const std::string& name) {
    T v{};
    if constexpr (std::is_floating_point_v<T>) {
        auto [p, ec] = std::from_chars(w.data(), w.data() + w.size(), v);
        if (ec == std::errc::result_out_of_range) v = std::numeric_limits<T>::infinity();  // VTK writes inf as a big number
        else if (ec != std::errc{} || p != w.data() + w.size()) {
            const std::string l(w);
            if (l == "nan" || l == "-nan") v = std::numeric_limits<T>::quiet_NaN();
            else if (l == "inf") v = std::numeric_limits<T>::infinity();
            else if (l == "-inf") v = -std::numeric_limits<T>::infinity();
            else throw error(name + ": value " + std::to_string(i) + " is not a number: '" + std::string(w.substr(0, 40)) + "'");
        }
    } else {
        auto [p, ec] = std::from_chars(w.data(), w.data() + w.size(), v);
        if (ec != std::errc{} || p != w.data() + w.size())
            throw error(name + ": value " + std::to_string(i) + " is not " +
                        (ec == std::errc::result_out_of_range ? "in the range of the array's type" : "an integer") + ": '" +
                        std::string(w.substr(0, 40)) + "'");
    }
    std::memcpy(out.data() + i * sizeof(T), &v, sizeof(T));
}

}  // namespace

std::vector<std::byte> parse_ascii_values(std::span<const std::byte> bytes, scalar_type type, std::uint64_t count,
                                          const std::string& name) {
    const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    // Every value takes at least two characters (a digit and a separator), so a count the text
    // cannot hold is refused before allocating.
    if (count > text.size() / 2 + 1)
        throw error(name + ": holds at most " + std::to_string(text.size() / 2 + 1) + " ASCII values, the array needs " +
                    std::to_string(count));
    std::vector<std::byte> out(count * scalar_size(type));
    std::size_t pos = 0;
    for (std::uint64_t i = 0; i < count; ++i) {
        while (pos < text.size() && space(text[pos])) ++pos;
        if (pos >= text.size())
            throw error(name + ": holds " + std::to_string(i) + " ASCII values, the array needs " + std::to_string(count));
        std::size_t end = pos;
        while (end < text.size() && !space(text[end])) ++end;
        const std::string_view w = text.substr(pos, end - pos);
        switch (type) {
            case scalar_type::i8: put<std::int8_t>(out, i, w, name); break;
            case scalar_type::u8: put<std::uint8_t>(out, i, w, name); break;
            case scalar_type::i16: put<std::int16_t>(out, i, w, name); break;
            case scalar_type::u16: put<std::uint16_t>(out, i, w, name); break;
            case scalar_type::i32: put<std::int32_t>(out, i, w, name); break;
            case scalar_type::u32: put<std::uint32_t>(out, i, w, name); break;
            case scalar_type::f32: put<float>(out, i, w, name); break;
            case scalar_type::f64: put<double>(out, i, w, name); break;
        }
        pos = end;
    }
    return out;
}

std::size_t skip_ascii_values(std::span<const std::byte> bytes, std::size_t from, std::uint64_t count,
                              const std::string& name) {
    const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    std::size_t pos = from;
    for (std::uint64_t i = 0; i < count; ++i) {
        while (pos < text.size() && space(text[pos])) ++pos;
        if (pos >= text.size())
            throw error(name + ": holds " + std::to_string(i) + " ASCII values, the array needs " + std::to_string(count));
        while (pos < text.size() && !space(text[pos])) ++pos;
    }
    return pos;
}

std::vector<std::byte> ascii_text::decode(std::vector<std::byte> in, const step_file& f, std::uint64_t bytes) const {
    return parse_ascii_values(in, f.stored, bytes / scalar_size(f.stored), f.data.string());
}

}  // namespace tvvr
