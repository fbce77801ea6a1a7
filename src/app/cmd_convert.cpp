// tvvr convert: store a series bricked for direct distribution.
#include "app/cli.hpp"

namespace tvvr::app {

void add_convert_command(CLI::App& app, context& ctx) {
    auto* sub = app.add_subcommand("convert", "store a series bricked for direct distribution");
    sub->allow_extras();
    sub->callback([&ctx] { not_built(ctx, "convert", 3); });
}

}  // namespace tvvr::app
