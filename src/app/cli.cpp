// Wires the subcommands together and is the one place where errors become an exit status.
#include "app/cli.hpp"

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <exception>
#include <new>
#include <string>

#include "app/signals.hpp"
#include "app/usage.hpp"
#include "common/error.hpp"
#include "common/one_line.hpp"
#include "common/out_of_memory.hpp"
#include "common/stop_signal.hpp"
#include "common/version.hpp"

namespace tvvr::app {

namespace {

int parse_and_run(int argc, char** argv) {
    CLI::App app{"tvvr: a pipelined renderer for time-varying volume data", "tvvr"};
    app.require_subcommand(1);
    app.set_version_flag("-V,--version", std::string("tvvr ") + tvvr::version);
    context ctx;
    add_demo_command(app, ctx);
    add_synth_command(app, ctx);
    add_info_command(app, ctx);
    add_render_command(app, ctx);
    add_convert_command(app, ctx);
    add_model_command(app, ctx);
    add_view_command(app, ctx);
    add_explore_command(app, ctx);
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        // --help and --version print their text and succeed; a usage error is one line like
        // every other error (CLI11's own printer adds a second one) and exits 2, the status of
        // a usage error in POSIX tools (CLI11's own codes are 104-109).
        if (e.get_exit_code() == 0) return app.exit(e);
        std::fprintf(stderr, "%s\n", usage_line(app, e.what()).c_str());
        note_error_reported();
        return usage_status;
    } catch (const tvvr::usage_error& e) {
        // A value the option does not take, found by tvvr rather than CLI11: the same line.
        std::fprintf(stderr, "%s\n", usage_line(app, e.what()).c_str());
        note_error_reported();
        return usage_status;
    } catch (const stopped_by_signal& s) {
        // Only where stop_at_safe_points was on: the work unwound, removing its temporaries.
        std::fprintf(stderr, "tvvr: stopped by signal %d (%s); nothing partial was left\n", s.signal,
                     s.signal == SIGINT ? "SIGINT" : s.signal == SIGTERM ? "SIGTERM" : s.signal == SIGHUP ? "SIGHUP" : "?");
        note_error_reported();
        return 128 + s.signal;
    } catch (const tvvr::error& e) {
        std::fprintf(stderr, "tvvr: %s\n", one_line(e.what()).c_str());
        note_error_reported();
        return 1;
    } catch (const std::bad_alloc&) {
        // Sizes are checked against the machine's memory before a run; this is what is left.
        std::fprintf(stderr, "tvvr: not enough memory: an allocation failed\n");
        note_error_reported();
        return 1;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "tvvr: internal error: %s\n", one_line(e.what()).c_str());
        note_error_reported();
        return 3;
    }
    return ctx.status;
}

}  // namespace

int run(int argc, char** argv) {
    // Before anything else: a signal during start-up is one line and 128 + the signal, for
    // every subcommand (it ended tvvr by the signal).
    exit_on_signal();
    prepare_for_out_of_memory("tvvr");
    const int status = parse_and_run(argc, argv);
    // What went to stdout (info's table, the model's, the run's summary) is checked too: on a
    // full disk `tvvr info ... > f` lost it and exited 0.
    errno = 0;
    if (std::fflush(stdout) != 0 || std::ferror(stdout)) {
        const int e = errno;
        std::fprintf(stderr, "tvvr: standard output: cannot write: %s\n", e != 0 ? std::strerror(e) : "an earlier write failed");
        note_error_reported();
        return status != 0 ? status : 1;
    }
    return status;
}

}  // namespace tvvr::app
