// tvvr info: describe a series: steps, sizes, type, spacing, range.
#include "app/cli.hpp"

namespace tvvr::app {

void add_info_command(CLI::App& app, context& ctx) {
    auto* sub = app.add_subcommand("info", "describe a series: steps, sizes, type, spacing, range");
    sub->allow_extras();
    sub->callback([&ctx] { not_built(ctx, "info", 3); });
}

}  // namespace tvvr::app
