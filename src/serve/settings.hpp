// What the live view serves and how: its address and limits, and the run it shows. Plain values,
// decided once by the command line; the server asserts nothing about the run beyond them.
#pragma once

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace tvvr::serve {

struct settings {
    std::string address = "127.0.0.1";  // numeric IPv4 or IPv6 address to bind
    std::uint16_t port = 0;             // 0: a free port, chosen by the kernel
    // Required on every request (?token= or Authorization: Bearer) when not empty. The command
    // line generates one per run for a non-loopback address (new_token()) or takes --serve-token.
    std::string token;
    int max_connections = 32;  // open connections at once; the next gets 503
    // A connection that sends no complete request in this time is closed; so is a WebSocket
    // that answers no ping in this time.
    std::chrono::milliseconds idle_timeout{10000};
    // A WebSocket client with more than this waiting in its send buffer is skipped for a frame
    // (latest-frame-wins): a stalled browser costs at most this much memory.
    std::size_t client_buffer_bytes = 2u << 20;
    // Frames go out to the clients at most once per this interval (latest-frame-wins; the rows
    // of every frame go out at once): a page needs no more, and every frame sent out costs the
    // run's cores a PNG (read back or encoded) and a send to every client.
    std::chrono::milliseconds frame_interval{100};
    // explore: a steering WebSocket that acknowledges frames but has acknowledged none for this
    // long while a view of its waits for the window is treated as one that never acknowledges,
    // so a page that stops drawing (a background tab) does not stop the views of the others.
    std::chrono::milliseconds ack_wait{1000};
    // Encoded PNGs kept for the slider, newest first; older frames are read back from files.
    std::size_t cache_bytes = 32u << 20;
};

// The run the page shows, as the page's settings table and the timeline need it.
struct run_info {
    std::vector<std::pair<std::string, std::string>> settings;  // name, value: P, L, K, ...
    int groups = 1;         // L: one lane of the timeline per group
    int frames_total = 0;   // frames this run renders (or the directory holds)
    int width = 0, height = 0;
    bool finished = false;  // a finished run's directory (tvvr view): nothing more will come
    // Where frames that are no longer cached are read back from (the run's output directory),
    // and in which format; empty: nowhere (--no-output).
    std::filesystem::path frames_dir;
    bool png_files = false;  // frame_NNNN.png files are there (else EXR, converted on request)
    bool exr_files = false;
    bool frames_written = true;  // false with --no-output: a frame appears when assembled
    std::array<float, 3> background{0.0f, 0.0f, 0.0f};  // what EXR frames are composited over
};

}  // namespace tvvr::serve
