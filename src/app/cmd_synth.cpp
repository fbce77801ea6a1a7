// tvvr synth: write a deterministic analytic time-varying series as NRRD.
#include "app/cli.hpp"

namespace tvvr::app {

void add_synth_command(CLI::App& app, context& ctx) {
    auto* sub = app.add_subcommand("synth", "write a deterministic analytic time-varying series as NRRD");
    sub->allow_extras();
    sub->callback([&ctx] { not_built(ctx, "synth", 3); });
}

}  // namespace tvvr::app
