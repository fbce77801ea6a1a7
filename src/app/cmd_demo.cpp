// tvvr demo: make the built-in series and render it.
#include "app/cli.hpp"

namespace tvvr::app {

void add_demo_command(CLI::App& app, context& ctx) {
    auto* sub = app.add_subcommand("demo", "make the built-in series and render it");
    sub->allow_extras();
    sub->callback([&ctx] { not_built(ctx, "demo", 5); });
}

}  // namespace tvvr::app
