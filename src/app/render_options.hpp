// The options of tvvr render (shared by tvvr demo): text -> pipeline::options -> the run plan.
#pragma once

#include <array>
#include <string>

#include <CLI/CLI.hpp>

#include "app/choice.hpp"
#include "app/input_options.hpp"
#include "app/live_view.hpp"
#include "model/choose.hpp"
#include "pipeline/options.hpp"

namespace tvvr::app {

// "R,G,B" of a colour, as --background takes it.
std::string rgb_text(const std::array<float, 3>& c);
// --background R,G,B, each in [0, 1]; throws tvvr::error.
std::array<float, 3> parse_background(const std::string& s);

// What the command line says. Numbers and flags are bound straight into `o`, so their defaults
// are the library's (pipeline::options and the structs in it), written once; what needs parsing
// is kept as text here, its default the text of the library's default.
struct render_args : input_args {
    pipeline::options o;
    std::string out = "frames";
    int processors = 0;            // 0: the number of cores
    std::string partitions = "1";  // an integer dividing P, or auto
    std::string criterion = choice_text(model::criterion_names, model::criterion::overall);
    std::string io = choice_text(io::backend_kind_names, o.io.backend);
    std::string dist = choice_text(pipeline::distribution_names, o.flow.dist);
    std::string sync = choice_text(pipeline::sync_mode_names, o.flow.sync);
    std::string pin = choice_text(runtime::pin_mode_names, o.flow.pin);
    // PNG by default on the command line (image viewers show it); --format exr|both for the
    // linear premultiplied data. The library's default (pipeline::options) stays EXR.
    std::string format = choice_text(pipeline::frame_format_names, pipeline::frame_format::png);
    std::string compositor = choice_text(composite::strategy_names, o.flow.compositor);
    std::string shading = choice_text(on_off_names, o.view.render.shaded);
    std::string sampling = choice_text(render::sampling_names, render::sampling_of(o.view.render));
    std::string on_error = choice_text(on_error_names, o.io.skip_unreadable_steps);
    std::string image = std::to_string(o.view.camera.width) + "x" + std::to_string(o.view.camera.height);
    std::string background = rgb_text(o.output.background);
    std::string tf = o.view.transfer_function.preset_or_path;
    std::string tf_range = "data";                    // data or preset
    std::string annotate = "time,legend";             // or none
    std::string focus, up = "0,0,1", movie, camera_path;
    std::string steps;  // --steps FIRST:LAST[:STRIDE]; empty: all
    std::string time_interpolation = choice_text(pipeline::time_interpolation_names, o.interpolation);
    std::string crf;  // --crf: empty for the codec's default; its bounds depend on --movie's codec
    bool no_output = false, quiet = false;
    std::string metrics, summary;
    std::string contact_sheet;  // --contact-sheet FILE.png: after the run, --contact-sheet-frames frames side by side
    serve_args serve;  // --serve: the live view
    // The look (docs/rendering.md): how values map to colour and what the legend and time say.
    std::string scale = choice_text(render::value_scale_names, o.view.transfer_function.scale);
    std::string nan_color, nan_opacity;  // --nan-color R,G,B, --nan-opacity A; empty: the map's
    std::string legend_title, time_format, time_units;
};

// Adds every render option to `sub` (INPUT positional and --steps only when `with_input`).
void add_render_options(CLI::App* sub, render_args& a, bool with_input);

// The options the command line says: the text parsed, nothing checked (make_plan checks).
// Throws tvvr::usage_error for text that does not parse.
pipeline::options options_of(const render_args& a, const raw_options& raw);

// Parses, opens the series, makes the plan, runs it with a progress line and reports it
// (run_report). Returns the exit status (0, or 128 + signal when interrupted).
int run_render(const render_args& a, const std::string& dataset_label);

}  // namespace tvvr::app
