// tvvr view: the live view's page over a finished run's directory (its frames, its metrics CSV).
#include <memory>

#include "app/cli.hpp"
#include "app/live_view.hpp"
#include "serve/finished_run.hpp"

namespace tvvr::app {

void add_view_command(CLI::App& app, context& ctx) {
    auto* sub = app.add_subcommand("view", "serve the live view's page over a finished run's directory until Ctrl-C");
    struct view_args {
        std::string dir;
        std::string metrics;
        serve_args serve;
    };
    auto a = std::make_shared<view_args>();
    a->serve.listen = "127.0.0.1:0";
    sub->add_option("DIR", a->dir, "the run's output directory (frame_NNNN.png or .exr)")->required();
    sub->add_option("--metrics", a->metrics, "the run's --metrics CSV (default: DIR/metrics.csv when there is one)");
    add_serve_options(sub, a->serve, false);
    sub->callback([a, &ctx] {
        serve::frame_store store = serve::load_finished_run(a->dir, a->metrics, 64u << 20);
        const auto live = start_live_view(a->serve, std::move(store));
        live->serve_until_signal();
        ctx.status = live->failed() ? 1 : 0;
    });
}

}  // namespace tvvr::app
