// The divisors of a node count: every way of splitting P nodes into equal groups.
#pragma once

#include <vector>

namespace tvvr {

// The divisors of n, ascending (empty for n < 1): the valid numbers of groups L of n nodes.
inline std::vector<int> divisors(int n) {
    std::vector<int> out;
    for (int d = 1; d <= n; ++d)
        if (n % d == 0) out.push_back(d);
    return out;
}

}  // namespace tvvr
