// The render options: text parsed into pipeline::options, the plan made, the run, the progress line.
#include "app/render_options.hpp"

#include <unistd.h>

#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string_view>
#include <utility>
#include <system_error>
#include <vector>
#include <stdexcept>

#include "app/contact_sheet.hpp"
#include "app/run_report.hpp"
#include "app/signals.hpp"
#include "common/error.hpp"
#include "common/write_file.hpp"
#include "model/calibration_cache.hpp"
#include "output/frame.hpp"
#include "output/movie.hpp"
#include "pipeline/animator.hpp"
#include "pipeline/auto_run.hpp"
#include "pipeline/frame_output.hpp"
#include "pipeline/manifest.hpp"
#include "metrics/csv.hpp"
#include "pipeline/plan.hpp"
#include "serve/settings.hpp"
#include "volume/raw.hpp"
#include "volume/series.hpp"

namespace tvvr::app {
namespace {

std::array<float, 3> parse_rgb_text(const std::string& s) {
    double r, g, b;
    char tail;
    if (std::sscanf(s.c_str(), "%lf,%lf,%lf%c", &r, &g, &b, &tail) != 3 ||
        !(r >= 0 && r <= 1 && g >= 0 && g <= 1 && b >= 0 && b <= 1))
        throw tvvr::usage_error("--background " + s + ": expected R,G,B with each in [0, 1]");
    return {static_cast<float>(r), static_cast<float>(g), static_cast<float>(b)};
}

void parse_image(const std::string& s, camera_params& cam) {
    int w = 0, h = 0;
    char tail;
    if (std::sscanf(s.c_str(), "%dx%d%c", &w, &h, &tail) != 2 || w < 1 || h < 1 || w > 16384 || h > 16384)
        throw tvvr::usage_error("--image " + s + ": expected WxH with 1 <= W, H <= 16384");
    cam.width = w;
    cam.height = h;
}

int parse_partitions(const std::string& s) {
    try {
        std::size_t used = 0;
        const int L = std::stoi(s, &used);
        if (used != s.size()) throw std::invalid_argument("");
        return L;
    } catch (const std::exception&) {
        throw tvvr::usage_error("-L " + s + ": expected an integer dividing P, or auto");
    }
}

// Progress. On a terminal: one line, rewritten in place (frames done, frames per second, ETA).
// Elsewhere (a batch job's log): a whole line to stderr when 10 s have passed since the last
// one or another tenth of the frames is done, and at the end; lines come as frames appear.
struct progress {
    static constexpr double log_interval_s = 10;
    bool on = false;
    bool tty = false;
    int P = 0, L = 0;
    std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
    double last_line_s = 0;
    int last_tenth = 0;
    std::string l_text() const { return L > 0 ? std::to_string(L) : std::string("auto"); }
    void operator()(int done, int total) {
        if (!on || total <= 0) return;
        const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const double fps = t > 0 ? done / t : 0;
        const double eta = fps > 0 ? (total - done) / fps : 0;
        if (tty) {
            std::fprintf(stderr, "\r  frame %d/%d  %.1f fps  ETA %.1f s  P=%d L=%s   ", done, total, fps, eta, P, l_text().c_str());
            if (done == total) std::fprintf(stderr, "\n");
            std::fflush(stderr);
            return;
        }
        const int tenth = static_cast<int>(10LL * done / total);
        if (tenth <= last_tenth && t - last_line_s < log_interval_s && done != total) return;
        last_tenth = tenth;
        last_line_s = t;
        std::fprintf(stderr, "tvvr: frame %d/%d (%d%%), %.1f fps, ETA %.1f s, P=%d L=%s\n", done, total,
                     static_cast<int>(100LL * done / total), fps, eta, P, l_text().c_str());
        std::fflush(stderr);
    }
};

// --crf N: an integer (its bounds depend on --movie's codec, checked by the plan).
int parse_crf(const std::string& text) {
    int crf = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), crf);
    if (ec != std::errc() || end != text.data() + text.size()) throw tvvr::usage_error("--crf " + text + ": expected an integer");
    return crf;
}

// The output directory of one run: held by this run alone (output_dir_lock) from before the
// decision until the report is written; what is there decided against this run
// (pipeline::decide_output: --resume, --overwrite); the manifest of each L the run renders at
// written before its first frame. However the run ends, a manifest beside no frame goes, and a
// directory this run made and leaves empty (stopped or failed before its first frame, the lock
// file and manifest gone) goes too; rmdir removes only an empty one.
class run_output {
public:
    run_output(const series& s, const pipeline::options& o, bool quiet) : s_(s), o_(o), quiet_(quiet) {
        const output::settings& out = o.output;
        mode_ = out.resume ? (out.overwrite ? pipeline::existing_frames::resume_or_overwrite : pipeline::existing_frames::resume)
                           : (out.overwrite ? pipeline::existing_frames::overwrite : pipeline::existing_frames::refuse);
        // A directory that is not there yet is taken once make_plan has made it.
        std::error_code ec;
        if (out.write_frames && std::filesystem::is_directory(out.out_dir, ec)) lock_.emplace(out.out_dir);
        else if (out.write_frames && !std::filesystem::exists(std::filesystem::symlink_status(out.out_dir, ec))) made_ = true;
        decision_ = pipeline::decide_output(s, o, mode_);
        if (out.resume && !quiet) {
            if (decision_.resuming)
                std::printf("tvvr: --resume: %d of %zu frames are there and valid; rendering %zu\n", decision_.kept,
                            static_cast<std::size_t>(decision_.kept) + decision_.frames.size(), decision_.frames.size());
            else if (decision_.clear)
                std::printf("tvvr: --resume --overwrite: the frames there are of another run; replacing them, rendering %zu\n",
                            decision_.frames.size());
        }
    }
    run_output(const run_output&) = delete;
    run_output& operator=(const run_output&) = delete;
    ~run_output() {
        if (manifest_L_ != -1) {
            try {
                pipeline::drop_manifest_without_frames(o_.output.out_dir);
            } catch (...) {  // NOLINT(bugprone-empty-catch): best effort in a destructor
            }
        }
        lock_.reset();  // its file goes before the directory
        if (made_) ::rmdir(o_.output.out_dir.c_str());
    }

    // --resume: the timeline's frames left to render (every frame is there: none).
    const std::vector<int>& missing() const { return decision_.frames; }
    bool resumes() const { return o_.output.resume; }

    // Once the plan is made, before the first frame of L (-L auto: of each L it moves to): the
    // old frames go (--overwrite) and the manifest names this run's L.
    void start(int L) {
        if (!o_.output.write_frames || L == manifest_L_) return;
        if (!lock_) {
            lock_.emplace(o_.output.out_dir);
            // Made by this run a moment ago: what another run put there in between is not this
            // run's to decide about.
            if (pipeline::inspect_output_dir(o_.output.out_dir).frames > 0)
                throw tvvr::error(o_.output.out_dir.string() + ": another run wrote frames into it while this one started; run again");
        }
        if (decision_.clear) {
            const int removed = pipeline::clear_frames(o_.output.out_dir, decision_.doomed);
            if (!quiet_ && mode_ != pipeline::existing_frames::refuse && removed > 0)
                std::printf("tvvr: --overwrite: removed %d frame file%s of another run from %s (other files stay)\n", removed,
                            removed == 1 ? "" : "s", o_.output.out_dir.c_str());
        }
        decision_.clear = false;
        pipeline::options m = o_;
        m.flow.partitions = L;
        pipeline::write_manifest(o_.output.out_dir, pipeline::manifest_of(s_, m));
        manifest_L_ = L;
    }

private:
    const series& s_;
    const pipeline::options& o_;
    bool quiet_;
    pipeline::existing_frames mode_ = pipeline::existing_frames::refuse;
    bool made_ = false;  // this run makes the directory (make_plan)
    std::optional<pipeline::output_dir_lock> lock_;
    pipeline::output_decision decision_;
    int manifest_L_ = -1;
};

// The look: --scale, --nan-color, --nan-opacity, --legend-title, --time-format, --time-units.
void add_look_options(CLI::App* sub, render_args& a) {
    sub->add_option("--scale", a.scale,
                    "how values map to colour and opacity: " + names_in(render::value_scale_names) +
                        " (log: through log10 of the value, as ParaView's UseLogScale; the range must be positive, "
                        "values <= 0 are masked)")
        ->capture_default_str();
    sub->add_option("--nan-color", a.nan_color,
                    "R,G,B (each in [0, 1]) of NaN and masked voxels, as ParaView's NanColor (default: the colour map's, "
                    "where it has one; else they are transparent)");
    sub->add_option("--nan-opacity", a.nan_opacity,
                    "opacity in [0, 1] of NaN and masked voxels, as ParaView's NanOpacity (default: the colour map's, 1 "
                    "where it gives a NanColor without one); 0 draws them as empty space");
    sub->add_option("--legend-title", a.legend_title,
                    "the legend's caption (default: the array's name, component and units, as ParaView titles it)");
    sub->add_option("--time-format", a.time_format,
                    "printf-style text of the time label with one conversion of the time, as \"t = %.3f\" (units "
                    "follow)");
    sub->add_option("--time-units", a.time_units,
                    "units of the time label: converts between s, ms, us, ns, min, h and d, names the units of times "
                    "the files give none, or none (default: the files' units)");
}

// Sets the look's options of `o` from their text; throws tvvr::usage_error naming the option.
void apply_look_options(const render_args& a, pipeline::options& o) {
    render::tf_request& tf = o.view.transfer_function;
    tf.scale = parse_choice(render::value_scale_names, a.scale, "--scale");
    if (!a.nan_color.empty()) {
        double r, g, b;
        char tail;
        if (std::sscanf(a.nan_color.c_str(), "%lf,%lf,%lf%c", &r, &g, &b, &tail) != 3 ||
            !(r >= 0 && r <= 1 && g >= 0 && g <= 1 && b >= 0 && b <= 1))
            throw tvvr::usage_error("--nan-color " + a.nan_color + ": expected R,G,B with each in [0, 1]");
        tf.nan_color = std::array<double, 3>{r, g, b};
    }
    if (!a.nan_opacity.empty()) {
        double v = 0;
        const auto [end, ec] = std::from_chars(a.nan_opacity.data(), a.nan_opacity.data() + a.nan_opacity.size(), v);
        if (ec != std::errc() || end != a.nan_opacity.data() + a.nan_opacity.size() || !(v >= 0 && v <= 1))
            throw tvvr::usage_error("--nan-opacity " + a.nan_opacity + ": expected a number in [0, 1]");
        tf.nan_opacity = v;
    }
    output::annotation_set& an = o.output.annotations;
    an.legend_title = a.legend_title;
    an.time_format = a.time_format;
    an.time_units = a.time_units;
}

}  // namespace

std::string rgb_text(const std::array<float, 3>& c) {
    char text[64];
    std::snprintf(text, sizeof text, "%g,%g,%g", c[0], c[1], c[2]);
    return text;
}

std::array<float, 3> parse_background(const std::string& s) { return parse_rgb_text(s); }

std::uint64_t parse_size(const std::string& text, const std::string& option) {
    auto bad = [&] {
        return tvvr::usage_error(option + " " + text +
                                 ": expected a size such as 512M or 2G (K, M, G, T: powers of 1024; kB, MB, GB, TB: of 1000)");
    };
    double v = 0;
    const char* end = text.data() + text.size();
    const auto [p, ec] = std::from_chars(text.data(), end, v);
    if (ec != std::errc{} || !(v > 0) || !std::isfinite(v)) throw bad();
    const std::string_view unit(p, static_cast<std::size_t>(end - p));
    static constexpr std::pair<std::string_view, double> units[] = {
        {"", 1.0},     {"B", 1.0},          {"K", 0x1p10},       {"KiB", 0x1p10},     {"kB", 1e3},  {"KB", 1e3},
        {"M", 0x1p20}, {"MiB", 0x1p20},     {"MB", 1e6},         {"G", 0x1p30},       {"GiB", 0x1p30},
        {"GB", 1e9},   {"T", 0x1p40},       {"TiB", 0x1p40},     {"TB", 1e12}};
    for (const auto& [name, factor] : units)
        if (unit == name) {
            const double bytes = std::floor(v * factor);
            if (!(bytes >= 1) || bytes >= 0x1p64) throw bad();
            return static_cast<std::uint64_t>(bytes);
        }
    throw bad();
}

void add_render_options(CLI::App* sub, render_args& a, bool with_input) {
    pipeline::options& o = a.o;
    add_input_options(sub, a, with_input,
                      "value range lo,hi of the transfer function, or per-step: each frame by its own step's min/max");
    sub->add_option("-o,--output", a.out, "directory for the frames")->capture_default_str();
    sub->add_option("-P,--processors", a.processors, "rendering nodes (default: the number of cores)");
    sub->add_option("-L,--partitions", a.partitions, "groups of P/L nodes, an integer dividing P, or auto")->capture_default_str();
    sub->add_option("--criterion", a.criterion, "what -L auto minimises: " + names_in(model::criterion_names))
        ->capture_default_str();
    sub->add_flag("--recalibrate", o.flow.regroup.recalibrate, "-L auto: ignore the cached calibration ($XDG_CACHE_HOME/tvvr/) and measure again");
    sub->add_option("--readahead", o.io.readahead, "steps the host reads ahead (0: read each step when needed)")
        ->capture_default_str();
    sub->add_option("--io", a.io, "I/O backend: " + names_in(io::backend_kind_names))->capture_default_str();
    sub->add_option("--io-bandwidth", o.io.bandwidth_mbps, "limit reads to MBPS (10^6 bytes/s), 0 = unlimited")
        ->capture_default_str();
    sub->add_flag("--direct", o.io.direct, "O_DIRECT reads (buffered where the file system refuses)");
    sub->add_option("--distribution", a.dist,
                    names_in(pipeline::distribution_names) + " (direct: a store from tvvr convert)")
        ->capture_default_str();
    sub->add_option("--sync", a.sync, names_in(pipeline::sync_mode_names))->capture_default_str();
    sub->add_option("--pin", a.pin, "pin nodes to cores: " + names_in(runtime::pin_mode_names))->capture_default_str();
    sub->add_option("--format", a.format, names_in(pipeline::frame_format_names))->capture_default_str();
    sub->add_flag("--no-output", a.no_output, "render but write no frames (for measurement)");
    sub->add_option("--metrics", a.metrics, "write one CSV row per frame to FILE");
    sub->add_option("--summary", a.summary, "append one CSV row for the run to FILE");
    sub->add_option("--contact-sheet", a.contact_sheet,
                    "after the run, write FILE.png: frames of the run side by side, sampled evenly, each labelled with its time");
    sub->add_option("--contact-sheet-frames", o.output.sheet_tiles, "how many frames the contact sheet shows (1 to 1024)")
        ->capture_default_str();
    sub->add_flag("-q,--quiet", a.quiet, "no progress line and no summary");
    sub->add_flag("--resume", o.output.resume, "keep the frames of the same run (the directory's manifest) that read back; render the rest");
    sub->add_flag("--overwrite", o.output.overwrite, "replace the frames of another run in the output directory (else refused)");
    if (with_input)  // tvvr demo's --steps is the size of its built-in series
        sub->add_option("--steps", a.steps,
                        "render only steps FIRST to LAST (inclusive, from 0), every STRIDE-th: FIRST:LAST[:STRIDE], as VisIt's "
                        "movie wizard");
    sub->add_option("--frames", o.frames,
                    "N frames spread evenly over the selected steps' time (physical times where the files give them, step "
                    "indices otherwise); default: one frame per step")
        ->check(CLI::PositiveNumber);
    sub->add_option("--time-interpolation", a.time_interpolation,
                    "a frame between two steps: " + names_in(pipeline::time_interpolation_names) +
                        " (linear blends the two steps' voxels; nearest shows the closer step)")
        ->capture_default_str();
    sub->add_option("--on-error", a.on_error, "a step that cannot be read: stop the run, or skip the step")->capture_default_str();
    sub->add_option("--azimuth", o.view.camera.azimuth_deg, "camera azimuth in degrees")->capture_default_str();
    sub->add_option("--elevation", o.view.camera.elevation_deg, "camera elevation in degrees")->capture_default_str();
    sub->add_option("--distance", o.view.camera.distance, "camera distance in volume diagonals")->capture_default_str();
    sub->add_option("--fov", o.view.camera.fov_deg, "vertical field of view in degrees")->capture_default_str();
    sub->add_option("--focus", a.focus, "focal point X,Y,Z in world coordinates, origin included, as ParaView's CameraFocalPoint (default: the first step's centre)");
    sub->add_option("--up", a.up, "view-up direction X,Y,Z (world)")->capture_default_str();
    sub->add_option("--roll", o.view.camera.roll_deg, "turn the view up about the view direction by DEG (as ParaView's Roll)")
        ->capture_default_str();
    sub->add_option("--zoom", o.view.camera.zoom, "divide the view angle (or, with --ortho, the view height) by F")->capture_default_str();
    sub->add_option("--camera-path", a.camera_path, "JSON keyframes of the camera (docs/rendering.md); --orbit is its shorthand");
    sub->add_flag("--ortho", o.view.camera.ortho, "orthographic projection");
    sub->add_option("--image", a.image, "frame size WxH")->capture_default_str();
    sub->add_option("--orbit", o.view.camera.orbit_deg_per_frame, "turn the camera by DEG per frame")->capture_default_str();
    sub->add_option("--background", a.background, "R,G,B of PNG frames, each in [0, 1]")->capture_default_str();
    std::string presets;
    for (const auto& n : render::preset_names()) presets += (presets.empty() ? "" : ", ") + n;
    sub->add_option("--tf", a.tf, "transfer function: a ParaView colour-map JSON file or a preset (" + presets + ")")
        ->capture_default_str();
    sub->add_option("--tf-name", o.view.transfer_function.name, "the colour map to use from a --tf file that holds several");
    sub->add_option("--tf-range", a.tf_range,
                    "data: rescale the colour map to the value range (ParaView's default); preset: its x values are data values")
        ->capture_default_str();
    sub->add_option("--opacity-scale", o.view.transfer_function.opacity_scale, "multiply every opacity of the transfer function by S")
        ->capture_default_str();
    sub->add_option("--annotate", a.annotate, "what PNG and movie frames show: a list of time, legend, outline, axes; or none")
        ->capture_default_str();
    sub->add_option("--title", o.output.annotations.title, "a title drawn at the top of PNG and movie frames");
    sub->add_option("--movie", a.movie, "also write the animation as a movie: FILE.mp4 (H.264) or FILE.webm (VP9), yuv420p");
    sub->add_option("--fps", o.output.movie_settings.fps, "frames per second of the movie")->capture_default_str();
    sub->add_option("--crf", a.crf,
                    "movie quality, FFmpeg's constant rate factor: 0 to 51 for H.264, 0 to 63 for VP9 (lower is better; "
                    "default 23 for H.264, 31 for VP9)");
    sub->add_option("--step", o.view.render.step_voxels, "sample distance in voxels")->capture_default_str();
    sub->add_option("--shading", a.shading, names_in(on_off_names))->capture_default_str();
    sub->add_option("--sampling", a.sampling,
                    "where samples sit and what one stands for: " + names_in(render::sampling_names) +
                        " (per-pixel jittered ray starts; pre-integrated segments, steps up to 1 voxel when a frame is "
                        "split into bricks; docs/rendering.md)")
        ->capture_default_str();
    sub->add_option("--ert", o.view.render.ert, "early ray termination opacity (1 disables it)")->capture_default_str();
    sub->add_option("--compositor", a.compositor, names_in(composite::strategy_names))->capture_default_str();
    add_serve_options(sub, a.serve, true);
    sub->add_option("--memory-budget", a.memory_budget,
                    "resident memory the run may use, e.g. 512M or 2G (default: half of this machine's usable memory); "
                    "read-ahead shrinks first to fit it, then each node works on one frame at a time");
    add_look_options(sub, a);
}

namespace {

// What -L auto says after the run: where its calibration came from, its choice, each change.
void report_auto(const pipeline::regroup_report& ar, bool quiet) {
    if (!ar.cache_warning.empty()) std::fprintf(stderr, "tvvr: warning: %s\n", ar.cache_warning.c_str());
    if (quiet) return;
    if (ar.cache == model::cache_status::used)
        std::printf("tvvr: -L auto: calibration from the cache, %s\n", ar.cache_file.c_str());
    else if (ar.calibration_frames > 0)
        std::printf("tvvr: -L auto: calibrated on the run's first %d frames (rendered and kept, %.2f s)\n", ar.calibration_frames,
                    ar.calibration_s);
    if (!ar.why.empty()) std::printf("tvvr: -L auto: %s\n", ar.why.c_str());
    for (const auto& c : ar.changes)
        std::printf("tvvr: -L auto: L %d -> %d after %d frames: %s\n", c.from, c.to, c.after_frames, c.why.c_str());
}

}  // namespace

pipeline::options options_of(const render_args& a, const raw_options& raw) {
    pipeline::options o = a.o;
    pipeline::flow_settings& f = o.flow;
    f.processors = a.processors == 0 ? static_cast<int>(sysconf(_SC_NPROCESSORS_ONLN)) : a.processors;
    if (a.partitions == "auto") {
        f.partitions = 0;
    } else {
        f.partitions = parse_partitions(a.partitions);
        if (f.partitions == 0) (void)pipeline::check_partition(f.processors, 0);  // 0 is -L auto's
    }
    f.regroup.criterion = parse_choice(model::criterion_names, a.criterion, "--criterion");
    f.regroup.cache = model::cache_dir();
    f.dist = parse_choice(pipeline::distribution_names, a.dist, "--distribution");
    f.sync = parse_choice(pipeline::sync_mode_names, a.sync, "--sync");
    f.pin = parse_choice(runtime::pin_mode_names, a.pin, "--pin");
    f.compositor = parse_choice(composite::strategy_names, a.compositor, "--compositor");

    o.io.backend = parse_choice(io::backend_kind_names, a.io, "--io");
    o.io.skip_unreadable_steps = parse_choice(on_error_names, a.on_error, "--on-error");

    render::view_settings& v = o.view;
    v.render.shaded = parse_choice(on_off_names, a.shading, "--shading");
    render::set_sampling(v.render, parse_choice(render::sampling_names, a.sampling, "--sampling"));
    parse_image(a.image, v.camera);
    v.transfer_function.preset_or_path = a.tf;
    v.transfer_function.placement = a.tf_range == "data"     ? render::tf_placement::data_range
                                    : a.tf_range == "preset" ? render::tf_placement::preset_range
                                                             : throw tvvr::usage_error("--tf-range " + a.tf_range + ": expected data or preset");
    auto vec3_of = [](const std::string& s, const char* option) {
        double x, y, z;
        char tail;
        if (std::sscanf(s.c_str(), "%lf,%lf,%lf%c", &x, &y, &z, &tail) != 3 || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
            throw tvvr::usage_error(std::string(option) + " " + s + ": expected X,Y,Z");
        return std::array<double, 3>{x, y, z};
    };
    if (!a.focus.empty()) v.camera.focus = vec3_of(a.focus, "--focus");
    v.camera.up = vec3_of(a.up, "--up");
    v.camera_path = a.camera_path;
    v.range = raw.range;
    if (a.range == "per-step") v.range_scope = pipeline::range_mode::per_step;

    output::settings& out = o.output;
    out.format = parse_choice(pipeline::frame_format_names, a.format, "--format");
    out.background = parse_background(a.background);
    {
        const std::string title = out.annotations.title;
        out.annotations = output::parse_annotations(a.annotate);
        out.annotations.title = title;
    }
    apply_look_options(a, o);
    out.movie = a.movie;
    if (!a.crf.empty()) out.movie_settings.crf = parse_crf(a.crf);
    out.write_frames = !a.no_output;
    out.out_dir = a.out;
    out.contact_sheet = a.contact_sheet;
    out.metrics_csv = a.metrics;
    out.summary_csv = a.summary;

    o.interpolation = parse_choice(pipeline::time_interpolation_names, a.time_interpolation, "--time-interpolation");
    if (!a.steps.empty()) o.steps = pipeline::parse_step_selection(a.steps);
    o.catch_signals = true;

    // Memory: the budget, the min/max cache, and what the live view holds beside the run.
    if (!a.memory_budget.empty()) o.memory.budget = parse_size(a.memory_budget, "--memory-budget");
    o.memory.range_cache = model::cache_dir();
    if (!a.serve.listen.empty())
        o.memory.caller_bytes = serve::settings{}.cache_bytes +
                                static_cast<std::uint64_t>(a.serve.max_connections) * serve::settings{}.client_buffer_bytes;
    return o;
}

int run_render(const render_args& a, const std::string& dataset_label) {
    exit_on_signal_before_the_run();
    // Parse.
    raw_options raw = parse_input_options(a);
    pipeline::options o = options_of(a, raw);
    raw.skip_unreadable = o.io.skip_unreadable_steps;  // --on-error skip covers a file cut short at open too
    const series s = open_input(a, raw);

    // Plan: what the output directory holds decides which frames are left (--resume); every
    // check is make_plan's.
    run_output dir(s, o, a.quiet);
    if (dir.resumes()) {
        o.only_frames = dir.missing();
        if (o.only_frames.empty() && o.output.movie.empty()) return 0;
    }
    const pipeline::run_plan plan = pipeline::make_plan(s, o);
    if (dir.resumes() && o.only_frames.empty()) {
        // Every frame is there: only the movie is left to make, from their files.
        const stop_at_safe_points stop_cleanly;
        const int n = pipeline::write_movie_from_frames(plan);
        if (!a.quiet)
            std::printf("tvvr: --resume: every frame is there; %s made from their %d files\n", plan.output.movie.c_str(), n);
        return 0;
    }

    // Run, with a progress line and the live view.
    progress prog;
    prog.on = !a.quiet;
    prog.tty = isatty(STDERR_FILENO) != 0;
    prog.P = plan.flow.processors;
    prog.L = plan.flow.partitions;  // 0: auto
    std::mutex prog_mutex;  // frames appear on the host's thread; the progress is its own
    const pipeline::progress_fn on_frame = [&prog, &prog_mutex](int done, int total) {
        const std::lock_guard lock(prog_mutex);
        prog(done, total);
    };
    const auto live = start_live_view(a.serve, serve::frame_store(run_info_of(plan, dataset_label), 64u << 20));
    pipeline::appear_fn on_appear;
    if (live) on_appear = appear_in(*live);
    // From the manifest on, something is written: a signal stops at a safe point (the write in
    // progress removes its temporary; a manifest beside no frame goes), then the run's own
    // handler takes over; the report's files are written whole or not at all. With -L auto the
    // run calibrates on its own first frames (or takes the cached costs) and may move to another
    // L between frames: the manifest names each L before its first frame.
    const stop_at_safe_points stop_cleanly;
    const pipeline::result r = pipeline::run_animation(plan, on_frame, {}, {}, on_appear, [&](int L) { dir.start(L); });
    // A run stopped by Ctrl-C does not linger: the user asked for the process to end.
    if (live) end_live_view(a.serve, *live, r.signal == 0);

    // Report.
    if (r.regroup) report_auto(*r.regroup, a.quiet);
    const int status = report_run({.a = a,
                                   .plan = plan,
                                   .r = r,
                                   .dataset_label = dataset_label,
                                   .L = r.regroup ? r.regroup->final_L() : plan.flow.part.groups(),
                                   .calibration_s = r.regroup ? r.regroup->calibration_s : 0.0});
    if (status != 0 || plan.output.contact_sheet.empty()) return status;
    // --contact-sheet, once the run has written every frame: from the frame files.
    write_run_contact_sheet(plan, plan.output.contact_sheet, plan.output.sheet_tiles);
    if (!a.quiet) std::printf("  contact sheet: %s\n", plan.output.contact_sheet.c_str());
    return status;
}

}  // namespace tvvr::app
