// The command line's side of the live view: the --serve options, starting the server with the
// URL line, and handing it a run's frames.
#pragma once

#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "pipeline/plan.hpp"
#include "serve/server.hpp"

namespace tvvr::app {

struct serve_args {
    std::string listen;  // --serve ADDR:PORT; empty: no live view
    std::string token;   // --serve-token; empty: generated for a non-loopback address
    bool linger = false; // --serve-linger
    int max_connections = 32;
};

// --serve, --serve-token, --serve-linger (when `linger`), --serve-max-connections.
void add_serve_options(CLI::App* sub, serve_args& a, bool linger);

// Starts the server when --serve was given (else returns null) and prints
// "tvvr: live view at URL" on stderr once it listens. Throws tvvr::error for a bad address or
// one it cannot listen on.
std::unique_ptr<serve::server> start_live_view(const serve_args& a, serve::frame_store store);

// What the page shows of a run about to start.
serve::run_info run_info_of(const pipeline::run_plan& plan, const std::string& dataset);

// What the run calls on the host's thread with each frame: hands it to `live` (which must
// outlive the run).
pipeline::appear_fn appear_in(serve::server& live);

// After the run: tells the page it ended, then stops serving, or with --serve-linger (and
// `may_linger`) serves on until SIGINT or SIGTERM.
void end_live_view(const serve_args& a, serve::server& live, bool may_linger);

}  // namespace tvvr::app
