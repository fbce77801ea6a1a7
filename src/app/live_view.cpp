// --serve for tvvr render and tvvr view (see live_view.hpp).
#include "app/live_view.hpp"

#include <cassert>
#include <cstdio>
#include <limits>

#include "common/error.hpp"
#include "serve/rules.hpp"

namespace tvvr::app {

void add_serve_options(CLI::App* sub, serve_args& a, bool linger) {
    // Every --serve value is checked as the line is parsed: a usage error (exit 2) before
    // anything is read or listens.
    sub->add_option("--serve", a.listen, "live view: serve the run's page at ADDR:PORT (port 0: a free one)")
        ->check(CLI::Validator(
            [](std::string& t) -> std::string {
                try {
                    (void)serve::parse_listen(t, "--serve");
                    return {};
                } catch (const tvvr::error& e) {
                    const std::string what = e.what();  // "--serve 'TEXT': why"; CLI11 puts "--serve: " first
                    return what.starts_with("--serve ") ? what.substr(8) : what;
                }
            },
            "ADDR:PORT"));
    // The token goes into the printed URL and is compared as sent, so only characters a URL
    // carries as they are (serve/rules.hpp).
    sub->add_option("--serve-token", a.token,
                    "the live view's token: A-Z a-z 0-9 - . _ ~ (default: generated when ADDR is not loopback)")
        ->check(CLI::Validator([](std::string& t) { return serve::token_problem(t); }, "TOKEN"));
    if (linger) sub->add_flag("--serve-linger", a.linger, "keep serving the finished run until Ctrl-C");
    sub->add_option("--serve-max-connections", a.max_connections, "live view: open connections at most; the next gets 503")
        ->capture_default_str()
        ->check(CLI::Range(1, std::numeric_limits<int>::max()));
}

std::unique_ptr<serve::server> start_live_view(const serve_args& a, serve::frame_store store) {
    if (a.listen.empty()) return nullptr;
    const serve::listen_address where = serve::parse_listen(a.listen, "--serve");
    assert(a.max_connections >= 1);  // checked as the line was parsed
    serve::settings s;
    s.address = where.address;
    s.port = where.port;
    s.max_connections = a.max_connections;
    // Loopback needs no token unless one is given; any other address always has one.
    s.token = !a.token.empty() ? a.token : where.loopback ? std::string() : serve::new_token();
    auto live = std::make_unique<serve::server>(std::move(s), std::move(store), [](const std::string& line) {
        std::fprintf(stderr, "%s\n", line.c_str());
    });
    std::fprintf(stderr, "tvvr: live view at %s\n", live->url().c_str());
    std::fflush(stderr);
    return live;
}

serve::run_info run_info_of(const pipeline::run_plan& plan, const std::string& dataset) {
    const series& s = *plan.input;
    const camera_params& cam = plan.view.camera;
    // -L auto chooses (and may change) L during the run: lanes for the most groups it can take.
    const bool auto_l = plan.flow.auto_partitions();
    serve::run_info info;
    info.settings = {
        {"series", dataset},
        {"steps", std::to_string(s.size()) + " of " + std::to_string(s.dims.x) + " x " + std::to_string(s.dims.y) + " x " +
                      std::to_string(s.dims.z)},
        {"P (nodes)", std::to_string(plan.flow.processors)},
        {"L (groups)", auto_l ? std::string("auto") : std::to_string(plan.flow.partitions)},
        {"K (read-ahead)", std::to_string(plan.io.readahead)},
        {"distribution", pipeline::distribution_name(plan.flow.dist)},
        {"sync", pipeline::sync_name(plan.flow.sync)},
        {"image", std::to_string(cam.width) + " x " + std::to_string(cam.height)},
        {"I/O bandwidth", plan.io.bandwidth_mbps > 0 ? std::to_string(plan.io.bandwidth_mbps) + " MB/s" : std::string("unlimited")},
        {"output", plan.output.write_frames ? plan.output.out_dir.string() : std::string("none (--no-output)")},
    };
    info.groups = auto_l ? plan.flow.processors : plan.flow.partitions;
    info.frames_total = plan.frames();
    info.width = cam.width;
    info.height = cam.height;
    info.background = plan.output.background;
    info.frames_written = plan.output.write_frames;
    if (plan.output.write_frames) {
        info.frames_dir = plan.output.out_dir;
        info.png_files = plan.output.format != pipeline::frame_format::exr;
        info.exr_files = plan.output.format != pipeline::frame_format::png;
    }
    return info;
}

pipeline::appear_fn appear_in(serve::server& live) {
    return [&live](const metrics::frame_record& row, tvvr::image&& img) { live.publish(row, std::move(img)); };
}

void end_live_view(const serve_args& a, serve::server& live, bool may_linger) {
    live.finish();
    if (!a.linger || !may_linger) {
        live.stop();
        return;
    }
    std::fprintf(stderr, "tvvr: the run ended; the live view serves on until Ctrl-C\n");
    std::fflush(stderr);
    live.serve_until_signal();
}

}  // namespace tvvr::app
