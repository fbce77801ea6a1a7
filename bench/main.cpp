// tvvr-bench: sweeps and micro-benchmarks that write CSV; never asserts a time.
#include <cstdio>
#include <exception>
#include <new>
#include <string>

#include <CLI/CLI.hpp>

#include "app/usage.hpp"
#include "bench_common.hpp"
#include "common/error.hpp"
#include "common/huge_pages.hpp"
#include "common/one_line.hpp"
#include "common/out_of_memory.hpp"
#include "common/version.hpp"

[[gnu::constructor(101)]] static void prepare_early() {
    tvvr::prepare_for_out_of_memory("tvvr-bench");
    tvvr::keep_freed_memory();  // common/huge_pages.hpp
}

int main(int argc, char** argv) {
    CLI::App app{"tvvr-bench: measurements of tvvr, written as CSV", "tvvr-bench"};
    app.require_subcommand(1);
    app.set_version_flag("-V,--version", std::string("tvvr-bench ") + tvvr::version);
    int status = 0;
    tvvr::bench::add_runtime_bench(app, status);
    tvvr::bench::add_io_bench(app, status);
    tvvr::bench::add_render_bench(app, status);
    tvvr::bench::add_soak_bench(app, status);
    tvvr::bench::add_sweep_bench(app, status);
    tvvr::bench::add_plot_bench(app, status);
    tvvr::bench::add_paper_bench(app, status);
    tvvr::bench::add_regroup_bench(app, status);
    tvvr::bench::add_codec_bench(app, status);
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        if (e.get_exit_code() == 0) return app.exit(e);
        // As tvvr's: one line naming the subcommand's --help, status 2.
        std::fprintf(stderr, "%s\n", tvvr::app::usage_line(app, e.what()).c_str());
        return 2;
    } catch (const std::bad_alloc&) {
        std::fprintf(stderr, "tvvr-bench: not enough memory: an allocation failed\n");
        tvvr::note_error_reported();
        return 1;
    } catch (const std::exception& e) {
        tvvr::note_error_reported();
        std::fprintf(stderr, "tvvr-bench: %s\n", tvvr::one_line(e.what()).c_str());
        return 1;
    }
    return status;
}
