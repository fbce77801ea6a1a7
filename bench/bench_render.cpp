// tvvr-bench render: not built yet (issue 4).
#include <cstdio>

#include "bench_common.hpp"

namespace tvvr::bench {

void add_render_bench(CLI::App& app, int& status) {
    auto* sub = app.add_subcommand("render", "render benchmark (not built yet)");
    sub->allow_extras();
    sub->callback([&status] {
        std::fprintf(stderr, "tvvr-bench render: not built yet (issue 4)\n");
        status = 2;
    });
}

}  // namespace tvvr::bench
