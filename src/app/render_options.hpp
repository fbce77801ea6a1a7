// The options of tvvr render (shared by tvvr demo): parsed once into pipeline::options.
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "app/input_options.hpp"
#include "pipeline/animator.hpp"

namespace tvvr::app {

// What the command line says, as text where the text needs checking later (enums, sizes).
struct render_args : input_args {
    std::string out = "frames";
    int processors = 0;  // 0: the number of cores
    std::string partitions = "1";
    int readahead = 1;
    std::string io = "auto";
    double bandwidth_mbps = 0;
    bool direct = false;
    std::string dist = "bricks", sync = "dataflow", pin = "auto", format = "exr", compositor = "auto";
    std::string criterion = "overall";
    bool no_output = false, quiet = false, resume = false, recalibrate = false;
    std::string on_error = "stop";
    std::string metrics, summary;
    double azimuth = 35, elevation = 25, distance = 2, fov = 30, orbit = 0;
    bool ortho = false;
    std::string image = "256x256", background = "0,0,0";
    std::string tf = "vorticity";
    double step = 1.0;
    std::string shading = "on";
    double ert = 0.98;
};

// Adds every render option to `sub` (INPUT positional only when `with_input`).
void add_render_options(CLI::App* sub, render_args& a, bool with_input);

// Opens the series, runs the animator with a progress line and prints the summary; writes
// --metrics and --summary. Returns the exit status (0, or 128 + signal when interrupted).
int run_render(const render_args& a, const std::string& dataset_label);

}  // namespace tvvr::app
