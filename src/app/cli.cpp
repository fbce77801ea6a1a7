// Wires the subcommands together and is the one place where errors become an exit status.
#include "app/cli.hpp"

#include <cstdio>
#include <exception>
#include <new>
#include <string>

#include "common/error.hpp"
#include "common/one_line.hpp"
#include "common/out_of_memory.hpp"
#include "common/version.hpp"

namespace tvvr::app {

namespace {

// "tvvr render": the command line's deepest subcommand parsed so far, for the --help hint.
std::string command_path(CLI::App& app) {
    std::string path = app.get_name();
    for (CLI::App* at = &app;;) {
        const auto subs = at->get_subcommands();
        if (subs.empty()) break;
        at = subs.front();
        path += " " + at->get_name();
    }
    return path;
}

}  // namespace

int run(int argc, char** argv) {
    prepare_for_out_of_memory("tvvr");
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
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        // --help and --version print their text and succeed; a usage error is one line like
        // every other error (CLI11's own printer adds a second one) and exits 2, the status of
        // a usage error in POSIX tools (CLI11's own codes are 104-109).
        if (e.get_exit_code() == 0) return app.exit(e);
        std::string what = e.what();
        for (char& c : what)
            if (c == '\n') c = ' ';  // CLI11 wraps some of its own messages
        std::fprintf(stderr, "tvvr: %s (see %s --help)\n", one_line(what).c_str(), command_path(app).c_str());
        note_error_reported();
        return usage_status;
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

}  // namespace tvvr::app
