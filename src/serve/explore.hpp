// tvvr explore's rules as pure functions: a view's parameters read from a query or a JSON
// message over the session's current view, and kept views written as a camera path that
// tvvr render --camera-path takes. No URL reaches the file system: a map is one of a fixed list.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace tvvr::serve {

// What one view shows. Everything a request leaves out keeps the session's current value.
struct view_params {
    int step = 0;  // series step
    double azimuth = 0, elevation = 0, zoom = 1, roll = 0;
    std::string tf;                                     // one of view_limits::tf_names
    std::optional<std::pair<double, double>> range;     // lo < hi; none: the run's own range
    double opacity_scale = 1;
    int width = 256, height = 256;
    bool operator==(const view_params&) const = default;
};

// What a view may ask for.
struct view_limits {
    int steps = 1;                        // steps 0 .. steps - 1
    std::vector<double> step_times;       // each step's time (the files', else the step index)
    std::vector<std::string> tf_names;    // the maps a view may name (presets, and the --tf given)
    int max_side = 4096;                  // width and height at most
    std::int64_t max_pixels = 4 << 20;    // width x height at most (64 MiB of RGBA float per image)
    double max_opacity_scale = 1000;
};

// tvvr explore: the views the page may ask for and who renders them.
struct explore_session {
    view_params initial;   // the starting view (the command line's)
    view_limits limits;
    std::string series;    // the input, as the page names it
    bool physical_times = false;  // limits.step_times are the files' times (else step indices)
    std::pair<double, double> data_range{0, 1};  // the run's own value range (what range=data maps)
    // "tvvr render INPUT [options]": the start of the command line that makes the movie of the
    // kept path (render_command adds --camera-path, --range, --image).
    std::string command_base;
    std::array<float, 3> background{0.0f, 0.0f, 0.0f};  // what the views' PNGs are composited over
    // Server thread: render view `v` and hand its frame back through deliver_view(ticket, ...).
    // Must not block. `answer`: an HTTP request waits for this very view. Returns the ticket of
    // a view with no answer waiting that this one replaced before it was rendered (its frame
    // never comes, and is not told; 0: none), as view_queue::submit does.
    std::function<std::uint64_t(std::uint64_t ticket, const view_params& v, bool answer)> render;
};

// A parse: the view, or one line saying which parameter is wrong and why.
struct view_parse {
    std::optional<view_params> view;
    std::string error;
};

// GET /api/view?step=S&azimuth=A&elevation=E&zoom=Z&roll=R&tf=NAME&range=LO,HI&opacity_scale=X&width=W&height=H
// (and token=, ignored here). An unknown parameter, a repeated one, a value that is not a whole
// number or a finite number, or one out of its bounds is an error. `range=data` goes back to the
// run's own range. tf is percent-decoded ('+' is a space), everything else taken as sent.
view_parse parse_view_query(std::string_view target, const view_params& current, const view_limits& limits);

// A view change as JSON: {"step": 3, "azimuth": 10, ..., "range": [lo, hi] or null, "tf": "..."};
// "time" instead of "step" names the step nearest that time. Unknown keys are errors; so is
// text that is not one JSON object.
view_parse parse_view_json(std::string_view text, const view_params& current, const view_limits& limits);

// A client's acknowledgement of a pushed frame it has drawn: {"type":"got","ticket":N}, N the
// ticket of the frame's head. Anything else (a view change, a bad ticket) is not one: nullopt.
std::optional<std::uint64_t> parse_ack_json(std::string_view text);

// The view as the page and the API show it.
std::string view_json(const view_params& v);

// Keyframes kept from views, as the camera-path JSON tvvr render --camera-path reads
// (render/camera_path.hpp): {"keyframes": [{"frame": STEP, "azimuth": ..., "elevation": ...,
// "zoom": ..., "roll": ..., "tf": ..., "opacity_scale": ...}, ...]}, ordered by step, one per
// step (a later keyframe at the same step replaces the earlier). Rendered over every step (one
// frame per step, frame N is step N), the path reproduces each kept view at its step.
std::string camera_path_json(const std::vector<view_params>& keys);

// The keyframes in path order: sorted by step, the last kept one of each step.
std::vector<view_params> path_keys(const std::vector<view_params>& keys);

// The tvvr render command line that makes the movie of the kept path: `base` (the program, the
// input and the options given to explore that render takes as they are), then --camera-path
// FILE, and --range and --image of the current view.
std::string render_command(const std::string& base, const std::string& path_file, const view_params& current);

// GET /api/explore's answer: the series' steps and times, the maps, the current view, the number
// of keyframes and the render command line of the kept path.
std::string session_json(const explore_session& session, const view_params& current, std::size_t keyframes);

// Where one view's time went on the server's side, in milliseconds: waiting for the host to take
// it (wait: the frame in flight before it), its step read and cut and its view set up (read),
// the nodes' init, ray cast and composite (render), the hand-over from the host to the server's
// thread (handoff) and the PNG encode (encode). What is left of the time a client measured is
// transport, both ways.
struct view_timing {
    double wait = 0, read = 0, render = 0, handoff = 0, encode = 0;
};
// The W3C Server-Timing header's value: "wait;dur=0.02, read;dur=1.3, ..." (ms, as the header has them).
std::string server_timing_header(const view_timing& t);

// The WebSocket's messages: the head of a pushed frame (the PNG follows; with its "timing" in ms
// when given), and an error.
std::string pushed_view_json(std::uint64_t ticket, const std::optional<view_params>& view, const view_timing* timing = nullptr);
std::string error_json(std::string_view why);

// A word for a shell: as it is when it holds only safe characters, else in single quotes.
std::string shell_word(std::string_view w);

}  // namespace tvvr::serve
