// tvvr render: render a series into frames with the pipelined animator.
#include <memory>

#include "app/cli.hpp"
#include "app/render_options.hpp"

namespace tvvr::app {

void add_render_command(CLI::App& app, context& ctx) {
    auto* sub = app.add_subcommand("render", "render a series into frames with the pipelined animator");
    auto a = std::make_shared<render_args>();
    add_render_options(sub, *a, true);
    sub->callback([a, &ctx] {
        std::string label;
        for (const auto& i : a->inputs) label += (label.empty() ? "" : " ") + i;
        ctx.status = run_render(*a, label);
    });
}

}  // namespace tvvr::app
