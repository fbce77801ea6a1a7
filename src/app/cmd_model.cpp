// tvvr model: predict, simulate and choose the partitioning L.
#include "app/cli.hpp"

namespace tvvr::app {

void add_model_command(CLI::App& app, context& ctx) {
    auto* sub = app.add_subcommand("model", "predict, simulate and choose the partitioning L");
    sub->allow_extras();
    sub->callback([&ctx] { not_built(ctx, "model", 6); });
}

}  // namespace tvvr::app
