// The live view: an HTTP and WebSocket server (websocketpp on standalone Asio) on a thread of
// its own, never a node's nor the host's, serving the page, the API and the frames of one run.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "metrics/metrics.hpp"
#include "common/image.hpp"
#include "serve/explore.hpp"
#include "serve/frame_store.hpp"
#include "serve/settings.hpp"

namespace tvvr::serve {

// Filled only by tests.
struct server_hooks {
    // Called on the server's thread for every HTTP request before it is answered; an exception
    // it throws is a server error (the server ends with one warning).
    std::function<void(const std::string& target)> on_request;
};

class server {
public:
    // Binds s.address:s.port and starts serving on its own thread. `store` holds what is known
    // of the run so far (a finished run's rows and frames, or nothing yet); the server owns it
    // from now on. `warn` receives the one line of a server error (the caller prints it).
    // Throws tvvr::error naming the address when it cannot listen there.
    server(settings s, frame_store store, std::function<void(const std::string&)> warn, server_hooks hooks = {});
    // tvvr explore's server: the same page's explore mode, /api/view, the keyframes, and view
    // changes over /ws.
    server(settings s, frame_store store, std::function<void(const std::string&)> warn, explore_session session,
           server_hooks hooks = {});
    // stop(), then frees everything.
    ~server();
    server(const server&) = delete;
    server& operator=(const server&) = delete;

    std::uint16_t port() const;
    // http://HOST:PORT/ with ?token=... when a token is needed.
    std::string url() const;

    // Any one producer thread (the host's): a frame appeared, with its metrics row and its
    // assembled image (moved in; an empty image: none). Latest-frame-wins: a frame the server
    // has not taken yet is replaced by this one (its row is kept), so this never waits for the
    // server or its clients, copies no pixels, and at most two images are held at once.
    void publish(const metrics::frame_record& row, tvvr::image image);
    // Producer thread: the run ended; the page shows it finished and clients are told.
    void finish();

    // When the host took a view, sent its bricks to the group and had its frame assembled
    // (steady clock; default: not known). The answer's Server-Timing and the push's "timing".
    struct view_clock {
        std::chrono::steady_clock::time_point taken, sent, assembled;
    };
    // tvvr explore, any one producer thread (the host's): the frame of view `ticket`, moved in
    // (premultiplied RGBA); an empty image: a newer view replaced it before it was rendered.
    // `answer`: an HTTP request may wait for it. Never waits for the server. Frames no request
    // waits for are latest-wins until the server's thread takes them: one is held, the newest.
    void deliver_view(std::uint64_t ticket, tvvr::image image, bool answer = true, view_clock when = {});
    // The same producer: view `ticket` cannot be shown, `why` (one line naming the file): its
    // HTTP request gets 500 with it, the WebSockets an error message.
    void deliver_view_error(std::uint64_t ticket, std::string why);

    // Any thread but the server's: closes every connection (WebSockets with 1001, going away),
    // stops listening and joins the server's thread. Idempotent.
    void stop();
    // Any thread: closes every connection and stops listening, as stop() does, without waiting:
    // serve_until_signal() then returns. For a caller that must not join (tvvr explore's host,
    // when its run fails).
    void end_serving();
    // Blocks the calling thread until SIGINT or SIGTERM arrives (or the server fails), then
    // stops. For --serve-linger and tvvr view.
    void serve_until_signal();
    // The signal that ended serve_until_signal(), 0 when none did (any thread, after it returned).
    int caught_signal() const;

    // What the server did for its clients so far (any thread; counts, for tests and reports).
    struct stats {
        std::size_t most_buffered = 0;    // the largest send buffer of a WebSocket client after a send
        std::size_t largest_message = 0;  // the largest message sent (a frame's PNG)
        int frames_skipped = 0;           // frames a client did not get because its buffer was full
        std::uint64_t views_sent = 0;     // explore: views answered or pushed
        std::uint64_t views_superseded = 0;  // explore: HTTP view requests answered 503 (a newer view came)
        std::size_t most_views_held = 0;     // explore: the most delivered views the server's thread took at once
        std::uint64_t frames_held = 0;       // explore: pushes held for a WebSocket whose last frame is not yet acknowledged
        std::uint64_t acks_given_up = 0;     // explore: times a steering WebSocket acknowledged nothing for ack_wait while a view waited
    };
    stats statistics() const;

    // True once a server error ended the server (warned once); publish() then does nothing.
    bool failed() const;

    struct impl;

private:
    std::unique_ptr<impl> impl_;
};

}  // namespace tvvr::serve
