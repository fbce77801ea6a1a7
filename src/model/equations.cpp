// The closed forms of the model; each line names the paper's symbols.
#include "model/equations.hpp"

#include <algorithm>
#include <string>

#include "common/error.hpp"

namespace tvvr::model {

namespace {
void require_multiple(int N, int d, const char* eq) {
    if (N < 1 || d < 1 || N % d != 0)
        throw error(std::string("model: equation ") + eq + " needs N a positive multiple of " +
                    std::to_string(d) + ", got N = " + std::to_string(N));
}
}  // namespace

double eq_4_1(int N, double t_or_P) { return N * t_or_P; }

double eq_4_2(int N, int P, double t_io_1, double t_or_1) {
    require_multiple(N, P, "4.2");
    const double k = static_cast<double>(N / P);
    return k * std::max(t_or_1, P * t_io_1) + std::min(t_or_1 - t_io_1, (P - 1) * t_io_1);
}

double eq_4_3(int N, int L, double t_io, double t_or) {
    require_multiple(N, L, "4.3");
    const double groups_rounds = static_cast<double>(N / L);  // N / L
    return groups_rounds * std::max(t_or, L * t_io) + std::min(t_or - t_io, (L - 1) * t_io);
}

double overall_no_readahead(int N, int L, const step_cost& c) {
    const int last = N - 1;
    return c.t_or + std::max(last * c.t_io, (last / L) * c.t_or + (last % L) * c.t_io);
}

double overall_readahead_unbounded(int N, int L, const step_cost& c) {
    const double t_d = c.t_io - c.t_read;  // distribution, on host and group
    const double t_g = c.t_or - c.t_read;  // the group's share: receive, render, deliver
    double longest = 0;
    for (int i = 0; i < N; ++i) {
        const int m = N - 1 - i;
        const double chain = std::max(m * t_d, (m / L) * t_g + (m % L) * t_d);
        longest = std::max(longest, (i + 1) * c.t_read + chain);
    }
    return longest + t_g;
}

double overall_inbox(int N, int L, const step_cost& c) {
    const double t_g = c.t_or - c.t_io;
    const int rounds = (N + L - 1) / L;  // ceil(N / L): the steps of the last step's group
    return std::max(N * c.t_io + t_g, ((N - 1) % L + 1) * c.t_io + rounds * t_g);
}

double startup(const step_cost& c) { return c.t_or; }

double interframe(int N, double overall, double start) {
    return N > 1 ? (overall - start) / (N - 1) : 0.0;
}

}  // namespace tvvr::model
