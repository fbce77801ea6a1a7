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

// --crf N for the movie FILE: an integer within its codec's bounds (output::crf_limit), as
// FFmpeg's encoders take it; a usage error otherwise, and without --movie, where it would do
// nothing.
int parse_crf(const std::string& text, const std::string& movie) {
    int crf = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), crf);
    if (ec != std::errc() || end != text.data() + text.size()) throw tvvr::usage_error("--crf " + text + ": expected an integer");
    if (movie.empty()) throw tvvr::usage_error("--crf " + text + ": sets the quality of a --movie; give --movie FILE too");
    const output::crf_bound limit = output::crf_limit(movie);
    if (crf < 0 || crf > limit.max)
        throw tvvr::usage_error("--crf " + text + ": expected 0 to " + std::to_string(limit.max) + " for " + limit.codec + " (" +
                                movie + ")");
    return crf;
}

// --metrics and --summary can be written: checked before the output directory is made, so a
// missing directory fails now, not after every frame.
void check_csv_output(const std::string& file, const char* option, const std::vector<std::string>* summary_header) {
    if (file.empty()) return;
    const std::filesystem::path p(file);
    std::error_code ec;
    const std::filesystem::path dir = p.has_parent_path() ? p.parent_path() : std::filesystem::path(".");
    if (!std::filesystem::is_directory(dir, ec))
        throw tvvr::error(std::string(option) + " " + file + ": the directory " + dir.string() + " does not exist");
    if (::access(dir.c_str(), W_OK) != 0)
        throw tvvr::error(std::string(option) + " " + file + ": the directory " + dir.string() + " is not writable");
    const bool exists = std::filesystem::exists(p, ec);
    if (exists) {
        if (!std::filesystem::is_regular_file(p, ec)) throw tvvr::error(std::string(option) + " " + file + ": not a regular file");
        if (::access(p.c_str(), W_OK) != 0) throw tvvr::error(std::string(option) + " " + file + ": not writable");
        if (summary_header) (void)metrics::check_summary_header(p, *summary_header);
    }
    // A file written whole (the metrics; a new summary) goes through a temporary beside it: try
    // to create one now (under /proc, on a read-only mount, the create failed after every frame).
    if (!summary_header || !exists || std::filesystem::file_size(p, ec) == 0) check_can_create(p, std::string(option) + " " + file);
}

}  // namespace

std::string rgb_text(const std::array<float, 3>& c) {
    char text[64];
    std::snprintf(text, sizeof text, "%g,%g,%g", c[0], c[1], c[2]);
    return text;
}

std::array<float, 3> parse_background(const std::string& s) { return parse_rgb_text(s); }

void add_render_options(CLI::App* sub, render_args& a, bool with_input) {
    pipeline::options& o = a.o;
    add_input_options(sub, a, with_input,
                      "value range lo,hi of the transfer function, or per-step: each frame by its own step's min/max");
    sub->add_option("-o,--output", a.out, "directory for the frames")->capture_default_str();
    sub->add_option("-P,--processors", a.processors, "rendering nodes (default: the number of cores)");
    sub->add_option("-L,--partitions", a.partitions, "groups of P/L nodes, an integer dividing P, or auto")->capture_default_str();
    sub->add_option("--criterion", a.criterion, "what -L auto minimises: " + names_in(model::criterion_names))
        ->capture_default_str();
    sub->add_flag("--recalibrate", a.recalibrate, "-L auto: ignore the cached calibration ($XDG_CACHE_HOME/tvvr/) and measure again");
    sub->add_option("--readahead", o.readahead, "steps the host reads ahead (0: read each step when needed)")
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
    sub->add_option("--contact-sheet-frames", a.sheet_tiles, "how many frames the contact sheet shows")
        ->capture_default_str()
        ->check(CLI::Range(1, 1024));
    sub->add_flag("-q,--quiet", a.quiet, "no progress line and no summary");
    sub->add_flag("--resume", a.resume, "keep the frames of the same run (the directory's manifest) that read back; render the rest");
    sub->add_flag("--overwrite", a.overwrite, "replace the frames of another run in the output directory (else refused)");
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
    sub->add_option("--azimuth", o.camera.azimuth_deg, "camera azimuth in degrees")->capture_default_str();
    sub->add_option("--elevation", o.camera.elevation_deg, "camera elevation in degrees")->capture_default_str();
    sub->add_option("--distance", o.camera.distance, "camera distance in volume diagonals")->capture_default_str();
    sub->add_option("--fov", o.camera.fov_deg, "vertical field of view in degrees")->capture_default_str();
    sub->add_option("--focus", a.focus, "focal point X,Y,Z in world units (voxel index times spacing; default: the volume's centre)");
    sub->add_option("--up", a.up, "view-up direction X,Y,Z (world)")->capture_default_str();
    sub->add_option("--roll", o.camera.roll_deg, "turn the view up about the view direction by DEG (as ParaView's Roll)")
        ->capture_default_str();
    sub->add_option("--zoom", o.camera.zoom, "divide the view angle (or, with --ortho, the view height) by F")->capture_default_str();
    sub->add_option("--camera-path", a.camera_path, "JSON keyframes of the camera (docs/rendering.md); --orbit is its shorthand");
    sub->add_flag("--ortho", o.camera.ortho, "orthographic projection");
    sub->add_option("--image", a.image, "frame size WxH")->capture_default_str();
    sub->add_option("--orbit", o.camera.orbit_deg_per_frame, "turn the camera by DEG per frame")->capture_default_str();
    sub->add_option("--background", a.background, "R,G,B of PNG frames, each in [0, 1]")->capture_default_str();
    std::string presets;
    for (const auto& n : render::preset_names()) presets += (presets.empty() ? "" : ", ") + n;
    sub->add_option("--tf", a.tf, "transfer function: a ParaView colour-map JSON file or a preset (" + presets + ")")
        ->capture_default_str();
    sub->add_option("--tf-name", o.transfer_function.name, "the colour map to use from a --tf file that holds several");
    sub->add_option("--tf-range", a.tf_range,
                    "data: rescale the colour map to the value range (ParaView's default); preset: its x values are data values")
        ->capture_default_str();
    sub->add_option("--opacity-scale", o.transfer_function.opacity_scale, "multiply every opacity of the transfer function by S")
        ->capture_default_str();
    sub->add_option("--annotate", a.annotate, "what PNG and movie frames show: a list of time, legend, outline, axes; or none")
        ->capture_default_str();
    sub->add_option("--title", o.annotations.title, "a title drawn at the top of PNG and movie frames");
    sub->add_option("--movie", a.movie, "also write the animation as a movie: FILE.mp4 (H.264) or FILE.webm (VP9), yuv420p");
    sub->add_option("--fps", o.movie_settings.fps, "frames per second of the movie")->capture_default_str();
    sub->add_option("--crf", a.crf,
                    "movie quality, FFmpeg's constant rate factor: 0 to 51 for H.264, 0 to 63 for VP9 (lower is better; "
                    "default 23 for H.264, 31 for VP9)");
    sub->add_option("--step", o.render.step_voxels, "sample distance in voxels")->capture_default_str();
    sub->add_option("--shading", a.shading, names_in(on_off_names))->capture_default_str();
    sub->add_option("--sampling", a.sampling,
                    "where samples sit and what one stands for: " + names_in(render::sampling_names) +
                        " (per-pixel jittered ray starts; pre-integrated segments, steps up to 1 voxel when a frame is "
                        "split into bricks; docs/rendering.md)")
        ->capture_default_str();
    sub->add_option("--ert", o.render.ert, "early ray termination opacity (1 disables it)")->capture_default_str();
    sub->add_option("--compositor", a.compositor, names_in(composite::strategy_names))->capture_default_str();
    add_serve_options(sub, a.serve, true);
}

pipeline::options options_of(const render_args& a, const raw_options& raw) {
    // Everything else is checked by make_plan, once the series is open.
    pipeline::options o = a.o;
    o.processors = a.processors == 0 ? static_cast<int>(sysconf(_SC_NPROCESSORS_ONLN)) : a.processors;
    if (a.partitions != "auto") o.partitions = parse_partitions(a.partitions);
    o.io.backend = parse_choice(io::backend_kind_names, a.io, "--io");
    o.dist = parse_choice(pipeline::distribution_names, a.dist, "--distribution");
    o.sync = parse_choice(pipeline::sync_mode_names, a.sync, "--sync");
    o.pin = parse_choice(runtime::pin_mode_names, a.pin, "--pin");
    o.format = parse_choice(pipeline::frame_format_names, a.format, "--format");
    o.compositor = parse_choice(composite::strategy_names, a.compositor, "--compositor");
    o.render.shaded = parse_choice(on_off_names, a.shading, "--shading");
    render::set_sampling(o.render, parse_choice(render::sampling_names, a.sampling, "--sampling"));
    o.skip_unreadable_steps = parse_choice(on_error_names, a.on_error, "--on-error");
    o.interpolation = parse_choice(pipeline::time_interpolation_names, a.time_interpolation, "--time-interpolation");
    if (!a.steps.empty()) o.steps = pipeline::parse_step_selection(a.steps);
    parse_image(a.image, o.camera);
    o.background = parse_background(a.background);
    o.transfer_function.preset_or_path = a.tf;
    o.transfer_function.placement = a.tf_range == "data"     ? render::tf_placement::data_range
                                    : a.tf_range == "preset" ? render::tf_placement::preset_range
                                                             : throw tvvr::usage_error("--tf-range " + a.tf_range + ": expected data or preset");
    {
        const std::string title = o.annotations.title;
        o.annotations = output::parse_annotations(a.annotate);
        o.annotations.title = title;
    }
    auto vec3_of = [](const std::string& s, const char* option) {
        double x, y, z;
        char tail;
        if (std::sscanf(s.c_str(), "%lf,%lf,%lf%c", &x, &y, &z, &tail) != 3 || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
            throw tvvr::usage_error(std::string(option) + " " + s + ": expected X,Y,Z");
        return std::array<double, 3>{x, y, z};
    };
    if (!a.focus.empty()) o.camera.focus = vec3_of(a.focus, "--focus");
    o.camera.up = vec3_of(a.up, "--up");
    o.camera_path = a.camera_path;
    o.movie = a.movie;
    if (!a.crf.empty()) o.movie_settings.crf = parse_crf(a.crf, a.movie);
    o.range = raw.range;
    if (a.range == "per-step") o.range_scope = pipeline::range_mode::per_step;
    o.write_frames = !a.no_output;
    o.out_dir = a.out;
    return o;
}

int run_render(const render_args& a, const std::string& dataset_label) {
    exit_on_signal_before_the_run();
    const raw_options raw = parse_input_options(a);

    pipeline::options o = options_of(a, raw);
    const bool auto_l = a.partitions == "auto";
    const model::criterion criterion = parse_choice(model::criterion_names, a.criterion, "--criterion");
    o.catch_signals = true;

    if (a.resume && a.no_output) throw tvvr::usage_error("--resume needs frames: it cannot go with --no-output");
    const series s = open_series(a.inputs, raw);
    // Every output is checked before the first frame, and before the output directory is made
    // (make_plan makes it last, once every other check passed).
    check_csv_output(a.metrics, "--metrics", nullptr);
    if (!a.contact_sheet.empty()) {
        if (a.no_output || o.format == pipeline::frame_format::none)
            throw tvvr::usage_error("--contact-sheet " + a.contact_sheet + ": needs frame files (not --no-output or --format none)");
        if (std::filesystem::path(a.contact_sheet).extension() != ".png")
            throw tvvr::usage_error("--contact-sheet " + a.contact_sheet + ": expected a .png file");
        // In the output directory (made by the plan, last) it is checked with the frames.
        auto dir_of = [](const std::filesystem::path& d) {
            std::filesystem::path c = std::filesystem::weakly_canonical(d).lexically_normal();
            return c.has_filename() ? c : c.parent_path();
        };
        const std::filesystem::path sheet(a.contact_sheet);
        if (dir_of(sheet.has_parent_path() ? sheet.parent_path() : std::filesystem::path(".")) != dir_of(a.out))
            check_can_create(sheet, "--contact-sheet " + a.contact_sheet);
    }
    {
        const std::vector<std::string> header = summary_columns();
        check_csv_output(a.summary, "--summary", &header);
    }
    o.partitions = auto_l ? 0 : o.partitions;
    const pipeline::existing_frames mode = a.resume ? (a.overwrite ? pipeline::existing_frames::resume_or_overwrite
                                                                   : pipeline::existing_frames::resume)
                                                    : (a.overwrite ? pipeline::existing_frames::overwrite
                                                                   : pipeline::existing_frames::refuse);
    // One run at a time in an output directory, held from before the decision until the report is
    // written; a directory that is not there yet is taken once make_plan has made it.
    // A directory this run made and leaves empty (stopped or failed before its first frame, the
    // lock file and manifest gone) goes too; rmdir removes only an empty one. Declared before the
    // lock, so that it runs after the lock's file is removed.
    struct remove_if_made_and_empty {
        std::filesystem::path dir;
        bool made = false;
        ~remove_if_made_and_empty() {
            if (made) ::rmdir(dir.c_str());
        }
    } made_dir;
    std::optional<pipeline::output_dir_lock> dir_lock;
    std::error_code dir_ec;
    if (o.write_frames && std::filesystem::is_directory(o.out_dir, dir_ec)) dir_lock.emplace(o.out_dir);
    else if (o.write_frames && !std::filesystem::exists(std::filesystem::symlink_status(o.out_dir, dir_ec))) made_dir = {o.out_dir, true};
    pipeline::output_decision out = pipeline::decide_output(s, o, mode);
    const bool run_auto = auto_l;
    if (a.resume) {
        if (!a.quiet) {
            if (out.resuming)
                std::printf("tvvr: --resume: %d of %zu frames are there and valid; rendering %zu\n", out.kept,
                            static_cast<std::size_t>(out.kept) + out.frames.size(), out.frames.size());
            else if (out.clear)
                std::printf("tvvr: --resume --overwrite: the frames there are of another run; replacing them, rendering %zu\n",
                            out.frames.size());
        }
        o.only_frames = out.frames;
        o.movie_from_files = !o.movie.empty();
        if (o.only_frames.empty()) {
            if (o.movie.empty()) return 0;
            // Every frame is there: only the movie is left to make, from their files.
            const pipeline::run_plan plan = pipeline::make_plan(s, o);
            const stop_at_safe_points stop_cleanly;
            const int n = pipeline::write_movie_from_frames(plan);
            if (!a.quiet) std::printf("tvvr: --resume: every frame is there; %s made from their %d files\n", o.movie.c_str(), n);
            return 0;
        }
    }
    // Once the plan is made: the old frames go (--overwrite) and the manifest names this run's
    // L, before the first frame (-L auto: before each stretch, as its L may change).
    int manifest_L = -1;
    auto start_output = [&](int L) {
        if (!o.write_frames || L == manifest_L) return;
        if (!dir_lock) {
            dir_lock.emplace(o.out_dir);
            // Made by this run a moment ago: what another run put there in between is not this
            // run's to decide about.
            if (pipeline::inspect_output_dir(o.out_dir).frames > 0)
                throw tvvr::error(o.out_dir.string() + ": another run wrote frames into it while this one started; run again");
        }
        if (out.clear) {
            const int removed = pipeline::clear_frames(o.out_dir, out.doomed);
            if (!a.quiet && mode != pipeline::existing_frames::refuse && removed > 0)
                std::printf("tvvr: --overwrite: removed %d frame file%s of another run from %s (other files stay)\n", removed,
                            removed == 1 ? "" : "s", o.out_dir.c_str());
        }
        out.clear = false;
        pipeline::options m = o;
        m.partitions = L;
        pipeline::write_manifest(o.out_dir, pipeline::manifest_of(s, m));
        manifest_L = L;
    };
    // However the run ends (an error, a stop, an exception from the run itself), a manifest
    // beside no frame goes: a failed run leaves nothing behind.
    struct drop_lonely_manifest {
        const std::filesystem::path& dir;
        const int& L;
        ~drop_lonely_manifest() {
            if (L == -1) return;
            try {
                pipeline::drop_manifest_without_frames(dir);
            } catch (...) {  // NOLINT(bugprone-empty-catch): best effort in a destructor
            }
        }
    } const drop{o.out_dir, manifest_L};
    // --contact-sheet, once the run has written every frame: from the frame files.
    auto finish_sheet = [&](int status, const pipeline::run_plan& plan) {
        if (status != 0 || a.contact_sheet.empty()) return status;
        const stop_at_safe_points stop_cleanly;
        write_run_contact_sheet(plan, a.contact_sheet, a.sheet_tiles);
        if (!a.quiet) std::printf("  contact sheet: %s\n", a.contact_sheet.c_str());
        return status;
    };
    progress prog;
    prog.on = !a.quiet;
    prog.tty = isatty(STDERR_FILENO) != 0;
    prog.P = o.processors;
    prog.L = o.partitions;
    std::mutex prog_mutex;  // frames appear on the host's thread; the progress is its own
    const pipeline::progress_fn on_frame = [&prog, &prog_mutex](int done, int total) {
        const std::lock_guard lock(prog_mutex);
        prog(done, total);
    };
    const int frames = o.only_frames.empty() ? pipeline::make_timeline(s, o.steps, o.frames, o.interpolation).size()
                                             : static_cast<int>(o.only_frames.size());
    serve::run_info info = run_info_of(o, dataset_label, s.size(), {s.dims.x, s.dims.y, s.dims.z}, frames);
    if (run_auto) {
        // -L auto chooses (and may change) L during the run: lanes for the most groups it can take.
        for (auto& [name, value] : info.settings)
            if (name == "L (groups)") value = "auto";
        info.groups = o.processors;
    }
    const auto live = start_live_view(a.serve, serve::frame_store(std::move(info), 64u << 20));
    pipeline::appear_fn on_appear;
    if (live) on_appear = appear_in(*live);
    if (!run_auto) {
        const pipeline::run_plan plan = pipeline::make_plan(s, o);
        prog.L = plan.part.groups();
        // From the manifest on, something is written: a signal stops at a safe point (the write
        // in progress removes its temporary; a manifest beside no frame goes), then the run's
        // own handler takes over.
        const stop_at_safe_points stop_cleanly;
        start_output(plan.part.groups());
        const pipeline::result r = pipeline::run_animation(plan, on_frame, {}, {}, on_appear);
        // A run stopped by Ctrl-C does not linger: the user asked for the process to end.
        if (live) end_live_view(a.serve, *live, r.signal == 0);
        const int status =
            report_run({.a = a, .plan = plan, .r = r, .dataset_label = dataset_label, .auto_l = false, .calibration_s = 0});
        return finish_sheet(status, plan);
    }
    // -L auto calibrates on the run's own first frames (or takes the cached costs) and may move
    // to another L between frames; its calibration is part of the run, not added to it.
    pipeline::auto_settings set;
    set.criterion = criterion;
    set.cache = model::cache_dir();
    set.recalibrate = a.recalibrate;
    set.on_partitions = [&](int L) { start_output(L); };
    pipeline::auto_result ar = pipeline::animate_auto(s, o, set, on_frame, {}, on_appear);
    const stop_at_safe_points stop_cleanly;  // the report's files are written whole or not at all
    if (live) end_live_view(a.serve, *live, ar.run.signal == 0);
    if (!ar.cache_warning.empty()) std::fprintf(stderr, "tvvr: warning: %s\n", ar.cache_warning.c_str());
    if (!a.quiet) {
        if (ar.cache == model::cache_status::used)
            std::printf("tvvr: -L auto: calibration from the cache, %s\n", ar.cache_file.c_str());
        else if (ar.calibration_frames > 0)
            std::printf("tvvr: -L auto: calibrated on the run's first %d frames (rendered and kept, %.2f s)\n",
                        ar.calibration_frames, ar.calibration_s);
        if (!ar.why.empty()) std::printf("tvvr: -L auto: %s\n", ar.why.c_str());
        for (const auto& c : ar.changes)
            std::printf("tvvr: -L auto: L %d -> %d after %d frames: %s\n", c.from, c.to, c.after_frames, c.why.c_str());
    }
    o.partitions = ar.changes.empty() ? ar.initial_L : ar.changes.back().to;  // the L the run ended with
    o.known_range = ar.run.range;  // not scanned again
    const pipeline::run_plan plan = pipeline::make_plan(s, o);  // for the report: the L it ended with
    const int status = report_run({.a = a, .plan = plan, .r = ar.run, .dataset_label = dataset_label, .auto_l = true,
                                   .calibration_s = ar.calibration_s});
    return finish_sheet(status, plan);
}

}  // namespace tvvr::app
