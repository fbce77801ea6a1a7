// tvvr explore: views of a series rendered on demand by the pipeline's nodes for a browser, which
// turns the views it keeps into a camera path and the tvvr render command line of the movie.
#include <algorithm>
#include <cstdint>
#include <csignal>
#include <cstdio>
#include <memory>
#include <thread>

#include "app/cli.hpp"
#include "app/render_options.hpp"
#include "app/signals.hpp"
#include "common/error.hpp"
#include "pipeline/on_demand.hpp"
#include "output/settings.hpp"
#include "pipeline/plan.hpp"
#include "render/transfer_function.hpp"
#include "serve/explore.hpp"
#include "serve/rules.hpp"
#include "serve/settings.hpp"
#include "volume/series.hpp"

namespace tvvr::app {
namespace {

// The server's PNG cache (explore's frames have no files to be read back from).
constexpr std::size_t explore_png_cache_bytes = 8u << 20;

// The options given to explore that tvvr render takes as they are, as its command line: the
// input, then every option set, but the live view's, those the kept path and the current view
// replace (the camera's angles, --range, --image, --camera-path, --orbit) and those that would
// change which frame shows which step (--steps, --frames: the path's keyframes are at steps).
std::string render_base(const render_args& a, const CLI::App* sub) {
    std::string cmd = "tvvr render";
    for (const auto& in : a.inputs) cmd += " " + serve::shell_word(in);
    static constexpr std::string_view replaced[] = {"--serve", "--serve-token", "--serve-linger", "--serve-max-connections",
                                                    "--azimuth", "--elevation", "--zoom", "--roll", "--range", "--image",
                                                    "--camera-path", "--orbit", "--steps", "--frames", "--help"};
    for (const CLI::Option* opt : sub->get_options()) {
        if (opt->count() == 0 || opt->get_positional()) continue;
        const std::string name = opt->get_name();
        if (std::find(std::begin(replaced), std::end(replaced), name) != std::end(replaced)) continue;
        if (opt->get_type_size() == 0) {  // a flag
            cmd += " " + name;
            continue;
        }
        for (const std::string& value : opt->results()) cmd += " " + name + " " + serve::shell_word(value);
    }
    return cmd;
}

int run_explore(const render_args& a, const CLI::App* sub) {
    exit_on_signal(" before serving");
    const raw_options raw = parse_input_options(a);
    pipeline::options o = options_of(a, raw);
    if (a.partitions == "auto") throw tvvr::usage_error("-L auto: explore renders every view under one L; give -L N");
    if (o.flow.dist != pipeline::distribution::bricks)
        throw tvvr::usage_error("--distribution " + a.dist + ": explore cuts each view's bricks from the steps it keeps; use bricks");
    int start_step = 0;
    if (!a.steps.empty()) start_step = pipeline::parse_step_selection(a.steps).first;  // the first view's step
    // Every step may be visited; nothing is written.
    o.steps.reset();
    o.frames = 0;
    o.catch_signals = false;  // the server takes the signals
    // The output part only goes into the render command line the page offers: checked as render
    // checks it (--crf within its codec's bounds, --fps...), so that the line it offers runs.
    output::check(o.output);
    const std::array<float, 3> background = o.output.background;
    o.output = output::settings{};
    o.output.write_frames = false;
    o.output.background = background;
    const series s = open_series(a.inputs, raw);
    if (start_step >= s.size())
        throw tvvr::error("--steps " + a.steps + ": the series has steps 0 to " + std::to_string(s.size() - 1));
    // What explore holds beside the plan's run, counted in its --memory-budget check (which lowers
    // --readahead, and with it the steps kept for visited views, K + 2, until the whole fits): the
    // server's PNG cache, a send buffer per connection, and the views' images at their largest
    // (every view may ask for max_pixels): one being assembled per group, the newest delivered
    // and waiting for the encoder, the one being encoded, and its RGB copy and PNG (at most as
    // large again). Requests that wait for their own view hold theirs between its delivery and
    // its encode only; they are not counted.
    const std::int64_t max_pixels = std::max<std::int64_t>(4 << 20, static_cast<std::int64_t>(o.view.camera.width) * o.view.camera.height);
    const int max_connections = a.serve.max_connections;
    o.memory.caller_bytes = explore_png_cache_bytes + static_cast<std::uint64_t>(max_connections) * serve::settings{}.client_buffer_bytes +
                            static_cast<std::uint64_t>(std::max(1, o.flow.partitions) + 3) * 16u * static_cast<std::uint64_t>(max_pixels);
    const pipeline::run_plan plan = pipeline::make_plan(s, o);

    // The first view: the command line's camera (on a --camera-path, its start), map and range.
    const camera_params base = plan.params_for(plan.line.frames.front());
    serve::explore_session session;
    serve::view_params& v = session.initial;
    v.step = start_step;
    v.azimuth = base.azimuth_deg;
    v.elevation = base.elevation_deg;
    v.zoom = base.zoom;
    v.roll = base.roll_deg;
    v.tf = a.tf;
    if (raw.range) v.range = std::pair{raw.range->lo, raw.range->hi};
    v.opacity_scale = o.view.transfer_function.opacity_scale;
    v.width = o.view.camera.width;
    v.height = o.view.camera.height;
    session.limits.steps = s.size();
    session.limits.step_times = plan.line.step_times;
    session.limits.tf_names = render::preset_names();
    if (std::find(session.limits.tf_names.begin(), session.limits.tf_names.end(), a.tf) == session.limits.tf_names.end())
        session.limits.tf_names.insert(session.limits.tf_names.begin(), a.tf);  // the --tf file given: the one file a view may name
    session.limits.max_side = std::max({4096, o.view.camera.width, o.view.camera.height});
    session.limits.max_pixels = max_pixels;
    std::string label;
    for (const auto& i : a.inputs) label += (label.empty() ? "" : " ") + i;
    session.series = label;
    session.physical_times = plan.line.physical_times;
    session.data_range = {plan.range.range.lo, plan.range.range.hi};
    session.command_base = render_base(a, sub);
    session.background = o.output.background;

    pipeline::view_queue queue;
    session.render = [&queue, base](std::uint64_t ticket, const serve::view_params& view, bool answer) -> std::uint64_t {
        pipeline::view_request r;
        r.ticket = ticket;
        r.answer = answer;
        r.step = view.step;
        r.camera = base;
        r.camera.azimuth_deg = view.azimuth;
        r.camera.elevation_deg = view.elevation;
        r.camera.zoom = view.zoom;
        r.camera.roll_deg = view.roll;
        r.camera.width = view.width;
        r.camera.height = view.height;
        r.tf = view.tf;
        if (view.range) r.range = value_range{view.range->first, view.range->second};
        r.opacity_scale = view.opacity_scale;
        return queue.submit(std::move(r));
    };

    serve::run_info info = run_info_of(plan, label);
    std::erase_if(info.settings, [](const auto& kv) { return kv.first == "output"; });
    info.frames_dir.clear();
    info.frames_written = false;
    serve_args listen = a.serve;
    if (listen.listen.empty()) listen.listen = "127.0.0.1:0";
    const auto live = start_live_view(listen, serve::frame_store(std::move(info), explore_png_cache_bytes), std::move(session));

    pipeline::views_result result;
    std::exception_ptr setup_failed;  // the run could not start (its I/O manager, its threads)
    std::thread host([&] {
        try {
            result = pipeline::serve_views(
                plan, o.view.transfer_function, queue,
                [&live](std::uint64_t ticket, bool answer, tvvr::image&& img, const pipeline::view_times& t) {
                    live->deliver_view(ticket, std::move(img), answer, {t.taken, t.sent, t.assembled});
                },
                [&live](std::uint64_t ticket, const std::string& why) {
                    std::fprintf(stderr, "tvvr: warning: %s\n", why.c_str());
                    live->deliver_view_error(ticket, why);
                },
                [&live] { live->end_serving(); });
        } catch (...) {
            setup_failed = std::current_exception();
            live->end_serving();
        }
    });
    live->serve_until_signal();  // until SIGINT, SIGTERM or SIGHUP, or the run or the server failed
    queue.close();
    host.join();
    if (setup_failed) std::rethrow_exception(setup_failed);
    if (result.error) std::rethrow_exception(result.error);
    if (live->failed()) return 1;
    const int sig = live->caught_signal();
    // The steps kept and read ahead are what the memory budget left (fit_memory may lower K).
    std::fprintf(stderr, "tvvr: explore: %llu views rendered, %llu steps read, up to %d kept (--readahead %d); stopped by %s\n",
                 static_cast<unsigned long long>(result.views), static_cast<unsigned long long>(result.steps_read),
                 std::max(1, plan.io.pool_steps), plan.io.readahead,
                 sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : sig == SIGHUP ? "SIGHUP" : "its end");
    return sig != 0 ? 128 + sig : 0;
}

}  // namespace

void add_explore_command(CLI::App& app, context& ctx) {
    auto* sub = app.add_subcommand("explore",
                                   "views of a series rendered on demand for the browser until Ctrl-C; kept views become a "
                                   "camera path for tvvr render");
    auto a = std::make_shared<render_args>();
    add_render_options(sub, *a, true);
    sub->callback([a, sub, &ctx] { ctx.status = run_explore(*a, sub); });
}

}  // namespace tvvr::app
