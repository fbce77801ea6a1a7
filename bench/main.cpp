// tvvr-bench: sweeps and micro-benchmarks that write CSV; never asserts a time.
#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>

#include "bench_common.hpp"
#include "common/error.hpp"

int main(int argc, char** argv) {
    CLI::App app{"tvvr-bench: measurements of tvvr, written as CSV", "tvvr-bench"};
    app.require_subcommand(1);
    int status = 0;
    tvvr::bench::add_runtime_bench(app, status);
    tvvr::bench::add_io_bench(app, status);
    tvvr::bench::add_render_bench(app, status);
    tvvr::bench::add_soak_bench(app, status);
    tvvr::bench::add_sweep_bench(app, status);
    tvvr::bench::add_plot_bench(app, status);
    tvvr::bench::add_paper_bench(app, status);
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "tvvr-bench: %s\n", e.what());
        return 1;
    }
    return status;
}
