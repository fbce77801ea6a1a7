#pragma once

#include <cstdio>
#include <string>

namespace tvvr {

// A number as messages write it: printf's %g (6 significant digits, no trailing zeros).
inline std::string format_g(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%g", v);
    return b;
}

}  // namespace tvvr
