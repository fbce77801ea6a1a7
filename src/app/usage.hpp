// A usage error as one line, the same for tvvr and tvvr-bench: "PROGRAM: MESSAGE (see PROGRAM
// SUBCOMMAND --help)", naming the deepest subcommand the command line reached.
#pragma once

#include <string>

#include <CLI/CLI.hpp>

#include "common/one_line.hpp"

namespace tvvr::app {

// "tvvr model predict": the command line's deepest subcommand parsed so far, for the --help hint.
inline std::string command_path(CLI::App& app) {
    std::string path = app.get_name();
    for (CLI::App* at = &app;;) {
        const auto subs = at->get_subcommands();
        if (subs.empty()) break;
        at = subs.front();
        path += " " + at->get_name();
    }
    return path;
}

// The line for `what` (CLI11's message, or a tvvr::usage_error's), without its newline. CLI11
// wraps some of its own messages; the line does not.
inline std::string usage_line(CLI::App& app, std::string what) {
    for (char& c : what)
        if (c == '\n') c = ' ';
    return app.get_name() + ": " + one_line(what) + " (see " + command_path(app) + " --help)";
}

}  // namespace tvvr::app
