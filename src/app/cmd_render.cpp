// tvvr render: render a series into frames with the pipelined animator.
#include "app/cli.hpp"

namespace tvvr::app {

void add_render_command(CLI::App& app, context& ctx) {
    auto* sub = app.add_subcommand("render", "render a series into frames with the pipelined animator");
    sub->allow_extras();
    sub->callback([&ctx] { not_built(ctx, "render", 5); });
}

}  // namespace tvvr::app
