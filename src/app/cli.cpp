// Wires the subcommands together and is the one place where errors become an exit status.
#include "app/cli.hpp"

#include <cstdio>
#include <exception>
#include <string>

#include "common/error.hpp"

namespace tvvr::app {

int run(int argc, char** argv) {
    CLI::App app{"tvvr: a pipelined renderer for time-varying volume data", "tvvr"};
    app.require_subcommand(1);
    app.set_version_flag("--version", "tvvr 0.1.0");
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
        // every other error (CLI11's own printer adds a second one).
        if (e.get_exit_code() == 0) return app.exit(e);
        std::string what = e.what();
        for (char& c : what)
            if (c == '\n') c = ' ';
        std::fprintf(stderr, "tvvr: %s (see tvvr --help)\n", what.c_str());
        return e.get_exit_code();
    } catch (const tvvr::error& e) {
        std::fprintf(stderr, "tvvr: %s\n", e.what());
        return 1;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "tvvr: internal error: %s\n", e.what());
        return 3;
    }
    return ctx.status;
}

}  // namespace tvvr::app
