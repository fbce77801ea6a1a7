// tvvr demo: make the built-in series (tvvr synth) and render it with the defaults.
#include <cstdio>
#include <memory>

#include "app/cli.hpp"
#include "app/contact_sheet.hpp"
#include "app/render_options.hpp"
#include "app/signals.hpp"
#include "common/error.hpp"
#include "output/frame.hpp"
#include "output/layout.hpp"
#include "volume/raw.hpp"
#include "volume/series.hpp"
#include "volume/synth.hpp"

namespace tvvr::app {

void add_demo_command(CLI::App& app, context& ctx) {
    auto* sub = app.add_subcommand("demo", "make the built-in series and render it");
    auto a = std::make_shared<render_args>();
    a->out = "demo-out";
    a->format = "both";
    a->o.output.overwrite = true;  // demo-out/ is the demo's own: a demo of another size replaces its frames
    a->o.view.camera.distance = 1.4;  // the structures fill the frame; the volume's corners may leave it
    add_render_options(sub, *a, false);
    struct data_args {
        std::string dir = "demo-data";
        int steps = 16;
        std::string size = "128";
    };
    auto d = std::make_shared<data_args>();
    sub->add_option("--data", d->dir, "where the built-in series is written (kept for reuse)")->capture_default_str();
    sub->add_option("--steps", d->steps, "time steps of the built-in series")->capture_default_str();
    sub->add_option("--size", d->size, "N or XxYxZ of the built-in series")->capture_default_str();
    sub->callback([a, d, &ctx] {
        if (d->steps < 1) throw tvvr::error("--steps " + std::to_string(d->steps) + ": at least 1");
        const dims3 dims = parse_dims(d->size, "--size");
        // Reuse the series when it is the one asked for: synth is deterministic.
        bool reuse = false;
        try {
            const series s = open_series({d->dir});
            reuse = s.size() == d->steps && s.dims == dims && s.type == scalar_type::f32;
        } catch (const tvvr::error&) {
        }
        if (!reuse) {
            std::filesystem::remove_all(d->dir);
            const double t = [&] {
                const stop_at_safe_points stop_cleanly;  // as tvvr synth
                return write_synth_series(d->dir, dims, scalar_type::f32, d->steps);
            }();
            if (!a->quiet) std::printf("tvvr demo: wrote %d steps of %s to %s/ (%.2f s)\n", d->steps, d->size.c_str(), d->dir.c_str(), t);
        }
        a->inputs = {d->dir};
        // The sheet of the run's frames (render --contact-sheet), unless nothing is written.
        if (!a->no_output && a->format != "none" && a->contact_sheet.empty())
            a->contact_sheet = (std::filesystem::path(a->out) / "contact_sheet.png").string();
        ctx.status = run_render(*a, d->dir);
    });
}

}  // namespace tvvr::app
