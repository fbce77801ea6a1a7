// The tvvr command line: one CLI11 application with one subcommand per file of src/app/.
#pragma once

#include <CLI/CLI.hpp>

namespace tvvr::app {

// The exit status of a command-line usage error (an unknown option, a missing argument).
inline constexpr int usage_status = 2;

// What a subcommand hands back to main: the process exit status.
struct context {
    int status = 0;
};

// Parses argv, runs the chosen subcommand, and turns a tvvr::error (or any exception)
// into one line on stderr and a non-zero status.
int run(int argc, char** argv);

void add_demo_command(CLI::App& app, context& ctx);
void add_synth_command(CLI::App& app, context& ctx);
void add_info_command(CLI::App& app, context& ctx);
void add_render_command(CLI::App& app, context& ctx);
void add_convert_command(CLI::App& app, context& ctx);
void add_model_command(CLI::App& app, context& ctx);
void add_view_command(CLI::App& app, context& ctx);
void add_explore_command(CLI::App& app, context& ctx);

}  // namespace tvvr::app
