// tvvr-bench runtime: not built yet (issue 2).
#include <cstdio>

#include "bench_common.hpp"

namespace tvvr::bench {

void add_runtime_bench(CLI::App& app, int& status) {
    auto* sub = app.add_subcommand("runtime", "runtime benchmark (not built yet)");
    sub->allow_extras();
    sub->callback([&status] {
        std::fprintf(stderr, "tvvr-bench runtime: not built yet (issue 2)\n");
        status = 2;
    });
}

}  // namespace tvvr::bench
