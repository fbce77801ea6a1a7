// tvvr-bench io: not built yet (issue 3).
#include <cstdio>

#include "bench_common.hpp"

namespace tvvr::bench {

void add_io_bench(CLI::App& app, int& status) {
    auto* sub = app.add_subcommand("io", "io benchmark (not built yet)");
    sub->allow_extras();
    sub->callback([&status] {
        std::fprintf(stderr, "tvvr-bench io: not built yet (issue 3)\n");
        status = 2;
    });
}

}  // namespace tvvr::bench
