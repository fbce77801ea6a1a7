// server::impl, the state and handlers of the live view's server: private to src/serve/, shared by
// server.cpp (connections, the live view's routes and pushes) and explore_routes.cpp (tvvr
// explore's routes). Every member is touched on the server's thread only, but where it says.
#pragma once

// websocketpp 0.8.2 still names Asio's deprecated types (io_service, io_service::strand,
// expires_from_now). Building only this file without ASIO_NO_DEPRECATED crashed: under separate
// compilation the macro changes what runtime/asio_impl.cpp compiles (asio_handler_allocate's
// return type, io_context::service's virtual functions), so the project defines it nowhere.
#ifdef ASIO_NO_DEPRECATED
#error "websocketpp needs Asio's deprecated names, and the macro must match runtime/asio_impl.cpp: see meson.build"
#endif

#include <atomic>
#include <chrono>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <asio/signal_set.hpp>
#include <asio/executor_work_guard.hpp>
#include <asio/steady_timer.hpp>
#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

#include "runtime/coalescing_slot.hpp"
#include "serve/explore.hpp"
#include "serve/frame_store.hpp"
#include "serve/rules.hpp"
#include "serve/server.hpp"
#include "serve/settings.hpp"

namespace tvvr::serve {

namespace http_status = websocketpp::http::status_code;

namespace detail {

using hdl_t = websocketpp::connection_hdl;


// What the host hands over between two takes: every row, and only the newest image.
struct update {
    std::vector<metrics::frame_record> rows;
    std::optional<tvvr::image> image;
    int image_step = -1;
    bool finished = false;
};
inline void merge(update& waiting, update&& next) {
    waiting.rows.insert(waiting.rows.end(), next.rows.begin(), next.rows.end());
    if (next.image) {
        waiting.image = std::move(next.image);  // latest-frame-wins
        waiting.image_step = next.image_step;
    }
    waiting.finished = waiting.finished || next.finished;
}

inline bool same_connection(const hdl_t& a, const hdl_t& b) { return !a.owner_before(b) && !b.owner_before(a); }

// explore: the views the host rendered since the server last took them.
struct view_delivery {
    std::uint64_t ticket = 0;
    tvvr::image image;  // empty: superseded, or `error`
    std::string error;  // the view's step could not be read: why
    bool answer = true;  // an HTTP request may wait for it
    server::view_clock when;
    // Deliveries no HTTP request waits for that this one replaced before the server's thread took
    // them: their tickets, so that the window knows their frames are out of the host.
    std::vector<std::uint64_t> replaced;
};
// Producer thread, under the slot's lock. A delivery no HTTP request waits for (a WebSocket's
// view, which is only pushed, and only the newest) replaces every such one still waiting: so
// however long the server's thread is kept from taking them, it holds one frame of them, plus
// those an HTTP request waits for (one per deferred request: the connection limit bounds them),
// and the tickets of those it replaced (8 bytes each; the window keeps the views asked for and
// only pushed to two at a time, so a real host has at most that many of them).
inline void merge_deliveries(std::vector<view_delivery>& waiting, std::vector<view_delivery>&& next) {
    for (auto& d : next) {
        if (!d.answer)
            std::erase_if(waiting, [&d](view_delivery& w) {
                if (w.answer) return false;
                d.replaced.push_back(w.ticket);
                d.replaced.insert(d.replaced.end(), w.replaced.begin(), w.replaced.end());
                return true;
            });
        waiting.push_back(std::move(d));
    }
}

// explore: a view's frame to encode as PNG, on the encoder's thread.
struct encode_job {
    std::uint64_t ticket = 0;
    tvvr::image image;
    bool answer = false;  // an HTTP request waits for it
    bool push = false;    // the newest frame for the WebSockets
    std::optional<view_params> view;  // what it shows (the push's head)
    view_timing timing;               // wait, read, render, handoff so far
};
struct encode_batch {
    std::vector<encode_job> answers;  // each an HTTP request waits for
    std::optional<encode_job> push;   // the newest frame only pushed
};
// Server thread, under the slot's lock. Latest-wins for the push: a newer one replaces a push not
// yet encoded (its PNG would be stale when done), unless a request waits for that one too.
inline void merge_encodes(encode_batch& waiting, encode_batch&& next) {
    for (auto& j : next.answers) waiting.answers.push_back(std::move(j));
    if (next.push) {
        if (waiting.push && waiting.push->answer) {
            waiting.push->push = false;
            waiting.answers.push_back(std::move(*waiting.push));
        }
        waiting.push = std::move(next.push);
    }
}

// Most kept views a session holds (POST beyond it is 400).
constexpr std::size_t max_keyframes = 1000;
// Views asked for and not yet delivered whose parameters the server remembers, to say which view
// a pushed frame shows. Frames come back in the order they were asked for, so every view older
// than a delivered one is forgotten then (it was superseded: its frame never comes); this bounds
// what a flood between two frames leaves.
constexpr std::size_t views_remembered = 4096;
}  // namespace detail

struct server::impl {
    using endpoint = websocketpp::server<websocketpp::config::asio>;
    using connection_ptr = endpoint::connection_ptr;
    using hdl_t = detail::hdl_t;
    using clock = std::chrono::steady_clock;

    settings cfg;
    frame_store store;
    std::function<void(const std::string&)> warn;
    server_hooks hooks;

    asio::io_context ctx{1};
    endpoint ep;
    asio::steady_timer sweep{ctx};
    std::optional<asio::signal_set> signals;
    std::thread thread;
    std::uint16_t port = 0;

    runtime::coalescing_slot<detail::update> slot;
    // Set once by the server's thread after a server error (release: the warning and the
    // closing of connections happen before); read by the producer (acquire) to stop handing over.
    std::atomic<bool> failed{false};
    // Set by stop() (any thread) so that it runs once; relaxed: stop() itself orders the rest
    // through the post and the join.
    std::atomic<bool> stopping{false};

    // Written by the server's thread, read by statistics(); relaxed: counts with no other data.
    std::atomic<std::size_t> most_buffered{0}, largest_message{0};
    std::atomic<int> frames_skipped{0};
    std::atomic<std::uint64_t> views_sent{0}, views_superseded{0};
    std::atomic<std::size_t> most_views_held{0};
    std::atomic<std::uint64_t> frames_held{0}, acks_given_up{0};
    std::atomic<int> caught{0};  // the signal serve_until_signal ended by; relaxed: read after the join

    // explore (server thread only, but `deliveries`).
    std::optional<explore_session> explore;
    view_params current;                           // the session's view: what a request leaves out
    std::uint64_t next_ticket = 1;
    // HTTP requests for a view, deferred until it comes. Held here: a deferred connection has no
    // read or write in flight, which is what otherwise keeps it alive.
    std::map<std::uint64_t, connection_ptr> waiting_views;
    struct asked_view {
        std::uint64_t ticket;
        view_params view;
        clock::time_point at;  // when the server asked the host for it
    };
    std::deque<asked_view> asked;  // recent tickets and their views
    std::uint64_t last_pushed = 0;                 // the newest ticket pushed to the WebSockets
    std::vector<view_params> keys;                 // kept views
    runtime::coalescing_slot<std::vector<detail::view_delivery>> deliveries;
    // explore's PNG encoder: a thread of its own, so that the server's thread goes on reading view
    // changes (and handing them to the host) while a frame is encoded. Fed by the server's thread
    // through `encodes`; each PNG goes back to the server's thread (finish_view). Started by the
    // explore constructor, joined by stop().
    asio::io_context encoder_ctx{1};
    std::optional<asio::executor_work_guard<asio::io_context::executor_type>> encoder_work;
    std::thread encoder;
    runtime::coalescing_slot<detail::encode_batch> encodes;
    std::atomic<std::uint64_t> frames_encoded{0};  // relaxed: a count

    // Server thread only, from here on.
    struct open_connection {
        hdl_t hdl;
        clock::time_point since;
        clock::time_point heard;  // a WebSocket's opening or its last pong
    };
    std::vector<open_connection> open;  // every connection accepted and not yet gone
    std::vector<hdl_t> refused;         // accepted over the limit: they get 503
    struct client {
        hdl_t hdl;
        std::size_t rows_sent = 0;
        // explore's pushes. A client that acknowledges the frames it has drawn ({"type":"got",
        // "ticket":N}) has at most unacked_limit() pushed and not acknowledged (2 for the steering
        // client, 1 for a watcher): a newer one waits here until an acknowledgement (latest-wins:
        // one frame, whose PNG the other clients share). A client that has never acknowledged
        // one, or stopped (ack_wait), gets every push its send buffer has room for.
        bool acks = false;
        std::vector<std::uint64_t> unacked;  // tickets pushed and not yet acknowledged, oldest first
        // Since when it owes an acknowledgement: its last one, or the push that made `unacked`
        // not empty (ack_wait counts from here).
        clock::time_point owed_since{};
        std::uint64_t held_ticket = 0;
        std::string held_head;
        png_bytes held_png;
    };
    std::vector<client> clients;  // open WebSockets
    // explore's credit window over the pipeline (server thread). The steering client is the
    // WebSocket that sent the newest view change. A view it (or any WebSocket) asks for goes to
    // the host only while fewer than window_frames pushed frames are in flight: asked of the
    // host and not delivered (in_host), delivered and being encoded (in_encoder), or pushed to
    // (or held for) the steering client and not acknowledged, when it acknowledges. Otherwise
    // the newest such view waits here (latest-wins, one) until a frame leaves the window. Every
    // stale frame the steering client sees after it sent a view was in flight when it sent it,
    // so it sees at most window_frames of them. HTTP views are not gated.
    static constexpr std::size_t window_frames = 2;
    hdl_t steering;
    std::vector<std::uint64_t> in_host, in_encoder;  // tickets of pushed views, ascending
    std::optional<view_params> waiting_push;          // the newest WebSocket view not yet asked for
    asio::steady_timer ack_timer{ctx};                // ack_wait: a steering client that stopped acknowledging
    bool ack_timer_armed = false;
    bool closing = false;
    clock::time_point last_ping = clock::now();

    impl(settings s, frame_store st, std::function<void(const std::string&)> w, server_hooks h)
        : cfg(std::move(s)), store(std::move(st)), warn(std::move(w)), hooks(std::move(h)) {}


    void prune();
    bool is_refused(const hdl_t& h) const;
    void on_accept(hdl_t h);
    // A WebSocket opened or answered a ping: it is alive for another idle_timeout.
    void heard(const hdl_t& h);
    static void set_common_headers(const connection_ptr& con) {
        con->append_header("Cache-Control", "no-store");
        con->append_header("X-Content-Type-Options", "nosniff");
        con->append_header("Content-Security-Policy",
                           "default-src 'self'; img-src 'self' blob:; connect-src 'self'; frame-ancestors 'none'");
    }
    // 421 Misdirected Request (RFC 9110) is past the end of websocketpp's list of codes, which
    // would call it "Unknown".
    static constexpr auto misdirected = static_cast<http_status::value>(421);
    static void set_status(const connection_ptr& con, http_status::value code) {
        if (code == misdirected) con->set_status(code, "Misdirected Request");
        else con->set_status(code);
    }
    static void reply(const connection_ptr& con, http_status::value code, std::string body,
                      std::string_view type = "text/plain; charset=utf-8") {
        set_status(con, code);
        con->replace_header("Content-Type", std::string(type));
        con->set_body(std::move(body));
    }
    // Why a request is refused by its Host or Origin (DNS rebinding, another site's page), as
    // a status and a line; ok when it is neither.
    struct refusal {
        http_status::value status = http_status::ok;
        std::string why;
    };
    refusal check_host_and_origin(const connection_ptr& con) const;
    void on_http(hdl_t h);
    // A frame's PNG for a push: one that cannot be read is not pushed (its request says why).
    png_bytes png_for_push(int step);
    void answer(const connection_ptr& con, const route& r, std::string_view target);
    // --- explore (explore_routes.cpp) ------------------------------------------------------
    // Asks the host for view `v` (latest-wins there) under a new ticket, remembered for the push.
    std::uint64_t ask(const view_params& v, bool answer);
    void answer_explore(const connection_ptr& con, const route& r, std::string_view target);
    // A view change from the page's WebSocket: one JSON object (parse_view_json); a bad one is
    // answered with an error message, the connection stays.
    void on_message(hdl_t h, endpoint::message_ptr msg);
    // Server thread: the views the host delivered. Each HTTP request waiting for one gets its PNG
    // (or 503 when a newer view replaced it before it was rendered); the newest view not yet
    // pushed goes to every WebSocket (one frame: the older ones are stale).
    void drain_views();
    // Where delivered view `d` spent its time up to the server's thread taking it at `took`.
    view_timing timing_of(const detail::view_delivery& d, clock::time_point took) const;
    // Encoder thread: encodes what waits in `encodes` and posts each PNG to the server's thread.
    void encode_waiting();
    // Server thread: view `ticket`'s PNG (null: it could not be encoded, `why`) to the request
    // that waits for it and, when `push` and still the newest, to every WebSocket.
    void finish_view(std::uint64_t ticket, bool answer, bool push, const png_bytes& png, const std::string& why,
                     const std::optional<view_params>& view, const view_timing& timing);
    // Sends text to an open WebSocket unless its send buffer is over the limit (a client that
    // never reads costs at most that); false when it was not sent.
    bool send_text_bounded(const hdl_t& h, const std::string& text);
    // The window: frames in flight now; the steering client, if it is open (else null).
    std::size_t in_flight();
    client* steering_client();
    // Asks the host for the waiting WebSocket view if the window has room; arms ack_wait's timer
    // while the steering client's unacknowledged frames keep it waiting.
    void ask_waiting();
    // The ack_wait timer: a steering client that has acknowledged nothing for cfg.ack_wait while a
    // view waits is treated as one that never acknowledges (its frames leave the window).
    void arm_ack_timer();
    void on_ack_timer();
    static std::size_t unacked_limit(bool steering_client) { return steering_client ? window_frames : 1; }
    // Pushes view `ticket`'s head and PNG to client `c`, or holds them while its last frame is not
    // acknowledged (replacing one held), or skips them while its send buffer is over the limit.
    void push_to(client& c, std::uint64_t ticket, const std::string& head, const png_bytes& png);
    // An acknowledgement from WebSocket `h`: the frame `ticket` is drawn; a frame held for it goes now.
    void on_ack(const hdl_t& h, std::uint64_t ticket);
    // A WebSocket closed: its frames leave the window.
    void on_ws_close(hdl_t h);
    // --- connections and the live view (server.cpp) ----------------------------------------
    bool on_validate(hdl_t h);
    void on_open(hdl_t h);
    // One client's share of an update: the rows it lacks, the newest frame, the end of the run.
    // A client whose send buffer is over the limit gets nothing this time (it catches up on the
    // rows later, and misses this frame): a stalled browser never makes the server hold more.
    void send_news(client& c, int step, const png_bytes& png);
    // The newest frame not yet sent out (latest-frame-wins), its step, and when a frame was last
    // sent out: frames go out at most once per cfg.frame_interval.
    std::optional<tvvr::image> held;
    int held_step = -1;
    clock::time_point last_frame{};
    asio::steady_timer pace{ctx};
    bool pace_armed = false;
    // The held frame as PNG bytes for the clients, and nothing held afterwards. Encoding a PNG is
    // the server's one real cost to the run (it shares the run's cores), so it is done only when
    // the frame cannot be had otherwise: a frame the run wrote as PNG is that file, read back;
    // a frame with a file (PNG or EXR) that nobody is connected to see is left there, to be read
    // or converted if it is asked for (null is returned); only a frame with no file
    // (--no-output) or an EXR-only frame with someone connected is encoded from the image.
    png_bytes send_out_held();
    // Server thread: takes what the host handed over and tells every client: the rows at once,
    // the newest frame once frame_interval has passed since the last (a timer sends it then;
    // a frame that comes before is replaced by it), and the end of the run with its last frame.
    void drain();
    // Every second (or idle_timeout / 4 when shorter): closes connections that have sent no
    // complete request for idle_timeout (and plain HTTP ones that have lived that long: a
    // client that never reads its answer), pings the WebSockets every idle_timeout / 2, and
    // closes a WebSocket whose last pong is idle_timeout old. (websocketpp's own pong timeout
    // is not used: it acts only through a handler, and each new ping restarts its timer.)
    void arm_sweep();
    // Server thread: no new connections; every open one is closed. run() returns once they are gone.
    void close_all();
    void fail(const std::string& what);
    // The server's thread. An exception out of a handler is a server error: one warning, then
    // the connections are closed and the loop drained; the run never sees it.
    void loop();
};

}  // namespace tvvr::serve
