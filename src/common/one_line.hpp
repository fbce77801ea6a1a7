// Keeping every message one printable line: a file name may hold a newline or a terminal escape.
#pragma once

#include <cstdio>
#include <string>
#include <string_view>

namespace tvvr {

// `s` with control characters written out: "\n", "\r", "\t", and "\xNN" for the others (ESC,
// DEL...). Bytes of UTF-8 sequences (0x80 and up) are kept as they are.
inline std::string one_line(std::string_view s) {
    std::string r;
    r.reserve(s.size());
    for (const char c : s) {
        const auto u = static_cast<unsigned char>(c);
        if (c == '\n') r += "\\n";
        else if (c == '\r') r += "\\r";
        else if (c == '\t') r += "\\t";
        else if (u < 0x20 || u == 0x7f) {
            char hex[8];
            std::snprintf(hex, sizeof hex, "\\x%02X", u);
            r += hex;
        } else {
            r += c;
        }
    }
    return r;
}

}  // namespace tvvr
