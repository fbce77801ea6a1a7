// The live view's server: websocketpp on standalone Asio, one thread, one io_context.
//
// websocketpp 0.8.2 still names Asio's deprecated types (io_service, io_service::strand,
// expires_from_now). Building only this file without ASIO_NO_DEPRECATED crashed: under separate
// compilation the macro changes what runtime/asio_impl.cpp compiles (asio_handler_allocate's
// return type, io_context::service's virtual functions), so the project defines it nowhere.
#ifdef ASIO_NO_DEPRECATED
#error "websocketpp needs Asio's deprecated names, and the macro must match runtime/asio_impl.cpp: see meson.build"
#endif

#include "serve/server.hpp"

#include <atomic>
#include <charconv>
#include <csignal>
#include <deque>
#include <map>
#include <optional>
#include <thread>

#include <asio/signal_set.hpp>
#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

#include "common/error.hpp"
#include "output/frame.hpp"
#include "runtime/coalescing_slot.hpp"
#include "serve/assets.hpp"
#include "serve/rules.hpp"

namespace tvvr::serve {

namespace {
using endpoint = websocketpp::server<websocketpp::config::asio>;
using connection_ptr = endpoint::connection_ptr;
using hdl_t = websocketpp::connection_hdl;
namespace http_status = websocketpp::http::status_code;
using clock = std::chrono::steady_clock;

// What the host hands over between two takes: every row, and only the newest image.
struct update {
    std::vector<metrics::frame_record> rows;
    std::optional<tvvr::image> image;
    int image_step = -1;
    bool finished = false;
};
void merge(update& waiting, update&& next) {
    waiting.rows.insert(waiting.rows.end(), next.rows.begin(), next.rows.end());
    if (next.image) {
        waiting.image = std::move(next.image);  // latest-frame-wins
        waiting.image_step = next.image_step;
    }
    waiting.finished = waiting.finished || next.finished;
}

bool same_connection(const hdl_t& a, const hdl_t& b) { return !a.owner_before(b) && !b.owner_before(a); }

// explore: the views the host rendered since the server last took them.
struct view_delivery {
    std::uint64_t ticket = 0;
    tvvr::image image;  // empty: superseded, or `error`
    std::string error;  // the view's step could not be read: why
};
void merge_deliveries(std::vector<view_delivery>& waiting, std::vector<view_delivery>&& next) {
    for (auto& d : next) waiting.push_back(std::move(d));
}

// Most kept views a session holds (POST beyond it is 400).
constexpr std::size_t max_keyframes = 1000;
// Views asked for and not yet delivered whose parameters the server remembers, to say which view
// a pushed frame shows. Frames come back in the order they were asked for, so every view older
// than a delivered one is forgotten then (it was superseded: its frame never comes); this bounds
// what a flood between two frames leaves.
constexpr std::size_t views_remembered = 4096;
}  // namespace

struct server::impl {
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

    runtime::coalescing_slot<update> slot;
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
    std::atomic<int> caught{0};  // the signal serve_until_signal ended by; relaxed: read after the join

    // explore (server thread only, but `deliveries`).
    std::optional<explore_session> explore;
    view_params current;                           // the session's view: what a request leaves out
    std::uint64_t next_ticket = 1;
    // HTTP requests for a view, deferred until it comes. Held here: a deferred connection has no
    // read or write in flight, which is what otherwise keeps it alive.
    std::map<std::uint64_t, connection_ptr> waiting_views;
    std::deque<std::pair<std::uint64_t, view_params>> asked;  // recent tickets and their views
    std::uint64_t last_pushed = 0;                 // the newest ticket pushed to the WebSockets
    std::vector<view_params> keys;                 // kept views
    runtime::coalescing_slot<std::vector<view_delivery>> deliveries;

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
    };
    std::vector<client> clients;  // open WebSockets
    bool closing = false;
    clock::time_point last_ping = clock::now();

    impl(settings s, frame_store st, std::function<void(const std::string&)> w, server_hooks h)
        : cfg(std::move(s)), store(std::move(st)), warn(std::move(w)), hooks(std::move(h)) {}

    void prune() {
        std::erase_if(open, [](const open_connection& c) { return c.hdl.expired(); });
        std::erase_if(refused, [](const hdl_t& h) { return h.expired(); });
        std::erase_if(clients, [](const client& c) { return c.hdl.expired(); });
    }
    bool is_refused(const hdl_t& h) const {
        for (const auto& r : refused)
            if (same_connection(r, h)) return true;
        return false;
    }

    void on_accept(hdl_t h) {
        prune();
        if (closing || static_cast<int>(open.size()) >= cfg.max_connections) {
            // Answered 503 once its request is in; beyond twice the limit not even that: closed
            // at once. websocketpp goes on to read the request of a connection terminated here
            // and arms its open-handshake timer for it (the read then finds the socket shut and
            // leaves the timer running), so the timer is switched off first: else each such
            // connection would hold the server's loop, and the run's exit, for idle_timeout.
            if (closing || static_cast<int>(refused.size()) >= cfg.max_connections) {
                if (auto con = ep.get_con_from_hdl(h)) {
                    con->set_open_handshake_timeout(0);
                    con->terminate(websocketpp::error::make_error_code(websocketpp::error::general));
                }
                return;
            }
            refused.push_back(h);
            return;
        }
        open.push_back({h, clock::now(), clock::now()});
    }
    // A WebSocket opened or answered a ping: it is alive for another idle_timeout.
    void heard(const hdl_t& h) {
        for (auto& c : open)
            if (same_connection(c.hdl, h)) c.heard = clock::now();
    }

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
    refusal check_host_and_origin(const connection_ptr& con) const {
        const std::string host = con->get_request_header("Host");
        if (host.empty()) return {http_status::bad_request, "a Host header is needed\n"};
        if (!host_ok(host, cfg.address, port))
            return {misdirected, "the Host header names another server: use localhost, 127.0.0.1, [::1] or the address the "
                                 "live view is bound to, with its port\n"};
        if (!origin_ok(con->get_request_header("Origin"), host))
            return {http_status::forbidden, "another origin's page may not use the live view (its Origin is not the page's own)\n"};
        return {};
    }

    void on_http(hdl_t h) {
        const connection_ptr con = ep.get_con_from_hdl(h);
        const std::string target = con->get_resource();
        if (hooks.on_request) hooks.on_request(target);
        set_common_headers(con);
        if (is_refused(h)) {
            con->append_header("Retry-After", "1");
            return reply(con, http_status::service_unavailable, "too many connections\n");
        }
        if (const refusal r = check_host_and_origin(con); r.status != http_status::ok) return reply(con, r.status, r.why);
        const std::string& method = con->get_request().get_method();
        const bool keyframes = explore && match_route(target).kind == route_kind::api_keyframes;
        if (method != "GET" && !(keyframes && (method == "POST" || method == "DELETE"))) {
            con->append_header("Allow", keyframes ? "GET, POST, DELETE" : "GET");
            return reply(con, http_status::method_not_allowed, keyframes ? "GET, POST or DELETE only\n" : "GET only\n");
        }
        if (!token_ok(cfg.token, target, con->get_request_header("Authorization"))) {
            con->append_header("WWW-Authenticate", "Bearer");
            return reply(con, http_status::unauthorized, "a token is needed: ?token=... or Authorization: Bearer ...\n");
        }
        // A frame file that cannot be served (a link, too large, unreadable, an EXR too large
        // to convert) fails its own request, never the server.
        try {
            answer(con, match_route(target), target);
        } catch (const tvvr::error& e) {
            reply(con, http_status::internal_server_error, std::string(e.what()) + "\n");
        } catch (const std::bad_alloc&) {
            reply(con, http_status::internal_server_error, "not enough memory for this answer\n");
        }
    }

    // A frame's PNG for a push: one that cannot be read is not pushed (its request says why).
    png_bytes png_for_push(int step) {
        if (step < 0) return nullptr;
        try {
            return store.png(step);
        } catch (const tvvr::error&) {
        } catch (const std::bad_alloc&) {
        }
        return nullptr;
    }

    void answer(const connection_ptr& con, const route& r, std::string_view target) {
        switch (r.kind) {
            case route_kind::asset: {
                // explore's page is the same page's other half: explore.html at "/".
                const asset* a = find_asset(explore && r.path == "/" ? std::string_view("/explore.html") : r.path);
                if (!a) return reply(con, http_status::not_found, "not found\n");
                return reply(con, http_status::ok, std::string(a->body), a->content_type);
            }
            case route_kind::api_run: return reply(con, http_status::ok, store.run_json(), "application/json");
            case route_kind::api_frames: {
                std::size_t from = 0;
                if (const auto f = query_param(target, "from")) {
                    const auto [end, ec] = std::from_chars(f->data(), f->data() + f->size(), from);
                    if (ec != std::errc{} || end != f->data() + f->size())
                        return reply(con, http_status::bad_request, "from: expected a number\n");
                }
                return reply(con, http_status::ok, store.frames_json(from), "application/json");
            }
            case route_kind::frame_png:
            case route_kind::latest_png: {
                const int step = r.kind == route_kind::latest_png ? store.latest_step() : r.step;
                const png_bytes png = step < 0 ? nullptr : store.png(step);
                if (!png) return reply(con, http_status::not_found, "no such frame (yet)\n");
                con->append_header("X-Frame-Step", std::to_string(step));
                return reply(con, http_status::ok, *png, "image/png");
            }
            case route_kind::websocket: return reply(con, http_status::upgrade_required, "a WebSocket\n");
            case route_kind::api_explore:
            case route_kind::api_view:
            case route_kind::api_keyframes:
            case route_kind::api_camera_path:
                if (explore) return answer_explore(con, r, target);
                break;
            case route_kind::not_found: break;
        }
        reply(con, http_status::not_found, "not found\n");
    }

    // --- explore ---------------------------------------------------------------------------

    // Asks the host for view `v` (latest-wins there) under a new ticket, remembered for the push.
    std::uint64_t ask(const view_params& v, bool answer) {
        const std::uint64_t ticket = next_ticket++;
        asked.emplace_back(ticket, v);
        while (asked.size() > views_remembered) asked.pop_front();
        explore->render(ticket, v, answer);
        return ticket;
    }

    void answer_explore(const connection_ptr& con, const route& r, std::string_view target) {
        const std::string& method = con->get_request().get_method();
        switch (r.kind) {
            case route_kind::api_explore:
                return reply(con, http_status::ok, session_json(*explore, current, path_keys(keys).size()), "application/json");
            case route_kind::api_view: {
                const view_parse p = parse_view_query(target, current, explore->limits);
                if (!p.view) return reply(con, http_status::bad_request, p.error + "\n");
                current = *p.view;
                if (con->defer_http_response()) return reply(con, http_status::internal_server_error, "cannot defer the answer\n");
                waiting_views.emplace(ask(current, true), con);
                return;
            }
            case route_kind::api_keyframes: {
                if (method == "DELETE") {
                    keys.clear();
                    return reply(con, http_status::ok, "{\"keyframes\":0}", "application/json");
                }
                if (method == "POST") {
                    const std::string& body = con->get_request_body();
                    view_params kept = current;
                    if (body.find_first_not_of(" \t\r\n") != std::string::npos) {
                        const view_parse p = parse_view_json(body, current, explore->limits);
                        if (!p.view) return reply(con, http_status::bad_request, p.error + "\n");
                        kept = *p.view;
                    }
                    if (keys.size() >= max_keyframes)
                        return reply(con, http_status::bad_request, "at most " + std::to_string(max_keyframes) + " keyframes are kept\n");
                    keys.push_back(kept);
                    return reply(con, http_status::ok,
                                 "{\"keyframes\":" + std::to_string(path_keys(keys).size()) + ",\"kept\":" + view_json(kept) + "}",
                                 "application/json");
                }
                std::string list = "[";
                for (const auto& k : path_keys(keys)) list += (list.size() > 1 ? "," : "") + view_json(k);
                return reply(con, http_status::ok, list + "]", "application/json");
            }
            case route_kind::api_camera_path:
                if (keys.empty()) return reply(con, http_status::not_found, "no keyframes kept yet (POST /api/keyframes)\n");
                con->append_header("Content-Disposition", "attachment; filename=\"camera_path.json\"");
                return reply(con, http_status::ok, camera_path_json(keys), "application/json");
            default: break;
        }
        reply(con, http_status::not_found, "not found\n");
    }

    // A view change from the page's WebSocket: one JSON object (parse_view_json); a bad one is
    // answered with an error message, the connection stays.
    void on_message(hdl_t h, endpoint::message_ptr msg) {
        if (!explore || closing || msg->get_opcode() != websocketpp::frame::opcode::text) return;
        const view_parse p = parse_view_json(msg->get_payload(), current, explore->limits);
        asio::error_code ec;
        const connection_ptr con = ep.get_con_from_hdl(h, ec);
        if (!p.view) {
            if (con) ec = con->send(error_json(p.error), websocketpp::frame::opcode::text);
            return;
        }
        current = *p.view;
        (void)ask(current, false);
    }

    // Server thread: the views the host delivered. Each HTTP request waiting for one gets its PNG
    // (or 503 when a newer view replaced it before it was rendered); the newest view not yet
    // pushed goes to every WebSocket (one frame: the older ones are stale).
    void drain_views() {
        std::optional<std::vector<view_delivery>> got = deliveries.take();
        if (!got || closing) return;
        png_bytes newest;
        std::uint64_t newest_ticket = 0;
        for (view_delivery& d : *got) {
            const auto waiting = waiting_views.find(d.ticket);
            asio::error_code ec;
            const connection_ptr con = waiting == waiting_views.end() ? nullptr : waiting->second;
            if (waiting != waiting_views.end()) waiting_views.erase(waiting);
            if (!d.error.empty()) {
                if (con) {
                    reply(con, http_status::internal_server_error, d.error + "\n");
                    con->send_http_response(ec);
                }
                const std::string msg = error_json(d.error);
                for (auto& c : clients)
                    if (const connection_ptr wc = ep.get_con_from_hdl(c.hdl, ec); wc && wc->get_state() == websocketpp::session::state::open)
                        ec = wc->send(msg, websocketpp::frame::opcode::text);
                continue;
            }
            if (d.image.width == 0) {
                if (!con) continue;
                views_superseded.fetch_add(1, std::memory_order_relaxed);
                con->append_header("Retry-After", "0");
                reply(con, http_status::service_unavailable, "a newer view replaced this one before it was rendered\n");
                con->send_http_response(ec);
                continue;
            }
            const bool push = d.ticket > last_pushed && !clients.empty();
            if (!con && !push) continue;
            const auto bytes = output::encode_png(d.image, explore->background);
            auto png = std::make_shared<const std::string>(reinterpret_cast<const char*>(bytes.data()), bytes.size());
            if (con) {
                views_sent.fetch_add(1, std::memory_order_relaxed);
                con->append_header("X-View-Ticket", std::to_string(d.ticket));
                reply(con, http_status::ok, *png, "image/png");
                con->send_http_response(ec);
            }
            if (push && d.ticket > newest_ticket) {
                newest = std::move(png);
                newest_ticket = d.ticket;
            }
        }
        std::uint64_t newest_delivered = 0;
        for (const view_delivery& d : *got) newest_delivered = std::max(newest_delivered, d.ticket);
        std::optional<view_params> view;
        for (const auto& [t, v] : asked)
            if (t == newest_ticket) view = v;
        while (!asked.empty() && asked.front().first <= newest_delivered) asked.pop_front();
        if (!newest) return;
        last_pushed = newest_ticket;
        const std::string head = pushed_view_json(newest_ticket, view);
        prune();
        for (auto& c : clients) {
            asio::error_code ec;
            const connection_ptr con = ep.get_con_from_hdl(c.hdl, ec);
            if (!con || con->get_state() != websocketpp::session::state::open) continue;
            if (con->get_buffered_amount() > cfg.client_buffer_bytes) {
                frames_skipped.fetch_add(1, std::memory_order_relaxed);
                continue;
            }
            ec = con->send(head, websocketpp::frame::opcode::text);
            if (!ec) ec = con->send(newest->data(), newest->size(), websocketpp::frame::opcode::binary);
            if (!ec) views_sent.fetch_add(1, std::memory_order_relaxed);
            largest_message.store(std::max(largest_message.load(std::memory_order_relaxed), newest->size()), std::memory_order_relaxed);
            most_buffered.store(std::max(most_buffered.load(std::memory_order_relaxed), con->get_buffered_amount()),
                                std::memory_order_relaxed);
        }
    }

    bool on_validate(hdl_t h) {
        const connection_ptr con = ep.get_con_from_hdl(h);
        const std::string target = con->get_resource();
        if (hooks.on_request) hooks.on_request(target);
        if (is_refused(h)) {
            con->set_status(http_status::service_unavailable);
            return false;
        }
        if (const refusal r = check_host_and_origin(con); r.status != http_status::ok) {
            set_status(con, r.status);
            return false;
        }
        if (!token_ok(cfg.token, target, con->get_request_header("Authorization"))) {
            con->set_status(http_status::unauthorized);
            return false;
        }
        if (match_route(target).kind != route_kind::websocket) {
            con->set_status(http_status::not_found);
            return false;
        }
        return true;
    }

    void on_open(hdl_t h) {
        heard(h);
        clients.push_back({h, 0});
        if (explore) return;  // explore's page asks for its views
        const int latest = store.latest_step();
        send_news(clients.back(), latest, png_for_push(latest));
    }

    // One client's share of an update: the rows it lacks, the newest frame, the end of the run.
    // A client whose send buffer is over the limit gets nothing this time (it catches up on the
    // rows later, and misses this frame): a stalled browser never makes the server hold more.
    void send_news(client& c, int step, const png_bytes& png) {
        asio::error_code ec;
        const connection_ptr con = ep.get_con_from_hdl(c.hdl, ec);
        if (!con || con->get_state() != websocketpp::session::state::open) return;
        if (con->get_buffered_amount() > cfg.client_buffer_bytes) {
            if (png) frames_skipped.fetch_add(1, std::memory_order_relaxed);
            return;
        }
        const auto done = static_cast<std::size_t>(store.frames_done());
        if (c.rows_sent < done) {
            ec = con->send("{\"type\":\"rows\",\"from\":" + std::to_string(c.rows_sent) + ",\"rows\":" + store.rows_json(c.rows_sent) + "}",
                           websocketpp::frame::opcode::text);
            if (!ec) c.rows_sent = done;
        }
        if (png && !ec) {
            ec = con->send("{\"type\":\"frame\",\"step\":" + std::to_string(step) + "}", websocketpp::frame::opcode::text);
            if (!ec) ec = con->send(png->data(), png->size(), websocketpp::frame::opcode::binary);
        }
        if (png) largest_message.store(std::max(largest_message.load(std::memory_order_relaxed), png->size()), std::memory_order_relaxed);
        most_buffered.store(std::max(most_buffered.load(std::memory_order_relaxed), con->get_buffered_amount()), std::memory_order_relaxed);
        if (store.finished() && !ec) ec = con->send(std::string("{\"type\":\"finished\"}"), websocketpp::frame::opcode::text);
    }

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
    png_bytes send_out_held() {
        const tvvr::image img = std::move(*held);
        held.reset();
        last_frame = clock::now();
        prune();
        const run_info& info = store.info();
        const bool has_file = !info.frames_dir.empty() && (info.png_files || info.exr_files);
        if (has_file && open.empty()) {
            store.set_latest(held_step);
            return nullptr;
        }
        png_bytes png;
        if (info.png_files) png = png_for_push(held_step);  // unreadable: encoded from the image below
        if (!png) {
            const auto bytes = output::encode_png(img, info.background);
            png = std::make_shared<const std::string>(reinterpret_cast<const char*>(bytes.data()), bytes.size());
        }
        store.put_png(held_step, png);
        return png;
    }

    // Server thread: takes what the host handed over and tells every client: the rows at once,
    // the newest frame once frame_interval has passed since the last (a timer sends it then;
    // a frame that comes before is replaced by it), and the end of the run with its last frame.
    void drain() {
        std::optional<update> u = slot.take();
        if (!u || closing) return;
        store.add_rows(u->rows);
        if (u->image) {
            held = std::move(u->image);
            held_step = u->image_step;
        }
        if (u->finished) store.finish();
        png_bytes png;
        int step = -1;
        if (held && (u->finished || clock::now() - last_frame >= cfg.frame_interval)) {
            step = held_step;
            png = send_out_held();
        } else if (held && !pace_armed) {
            pace_armed = true;
            pace.expires_at(last_frame + cfg.frame_interval);
            pace.async_wait([this](const asio::error_code& ec) {
                pace_armed = false;
                if (ec || closing || !held) return;
                const int step = held_step;
                const png_bytes png = send_out_held();
                prune();
                for (auto& c : clients) send_news(c, step, png);
            });
        }
        prune();
        for (auto& c : clients) send_news(c, step, png);
    }

    // Every second (or idle_timeout / 4 when shorter): closes connections that have sent no
    // complete request for idle_timeout (and plain HTTP ones that have lived that long: a
    // client that never reads its answer), pings the WebSockets every idle_timeout / 2, and
    // closes a WebSocket whose last pong is idle_timeout old. (websocketpp's own pong timeout
    // is not used: it acts only through a handler, and each new ping restarts its timer.)
    void arm_sweep() {
        sweep.expires_after(std::min<clock::duration>(std::chrono::seconds(1), cfg.idle_timeout / 4));
        sweep.async_wait([this](const asio::error_code& ec) {
            if (ec || closing) return;
            prune();
            const auto now = clock::now();
            const bool ping = now - last_ping >= cfg.idle_timeout / 2;
            if (ping) last_ping = now;
            for (const auto& c : open) {
                asio::error_code e;
                const connection_ptr con = ep.get_con_from_hdl(c.hdl, e);
                if (!con) continue;
                const bool websocket = con->get_state() == websocketpp::session::state::open;
                if (websocket && now - c.heard >= cfg.idle_timeout)
                    con->terminate(websocketpp::error::make_error_code(websocketpp::error::general));
                else if (websocket && ping)
                    con->ping("", e);
                if (!websocket && now - c.since >= cfg.idle_timeout)
                    con->terminate(websocketpp::error::make_error_code(websocketpp::error::general));
            }
            arm_sweep();
        });
    }

    // Server thread: no new connections; every open one is closed. run() returns once they are gone.
    void close_all() {
        if (closing) return;
        closing = true;
        sweep.cancel();
        pace.cancel();
        if (signals) signals->cancel();
        websocketpp::lib::error_code ec;
        ep.stop_listening(ec);
        prune();
        for (const auto& c : open) {
            const connection_ptr con = ep.get_con_from_hdl(c.hdl, ec);
            if (!con) continue;
            if (con->get_state() == websocketpp::session::state::open)
                con->close(websocketpp::close::status::going_away, "the run ended", ec);
            else if (con->get_state() == websocketpp::session::state::connecting)
                con->terminate(websocketpp::error::make_error_code(websocketpp::error::general));
        }
        for (const auto& h : refused)
            if (const connection_ptr con = ep.get_con_from_hdl(h, ec))
                con->terminate(websocketpp::error::make_error_code(websocketpp::error::general));
        for (auto& [ticket, con] : waiting_views) con->terminate(websocketpp::error::make_error_code(websocketpp::error::general));
        waiting_views.clear();
    }

    void fail(const std::string& what) {
        warn("tvvr: the live view stopped after an error (the run goes on): " + what);
        failed.store(true, std::memory_order_release);
    }

    // The server's thread. An exception out of a handler is a server error: one warning, then
    // the connections are closed and the loop drained; the run never sees it.
    void loop() {
        for (int attempt = 0; attempt < 3; ++attempt) {
            try {
                ctx.run();
                return;
            } catch (const std::exception& e) {
                if (!failed.load(std::memory_order_relaxed)) fail(e.what());
            } catch (...) {
                if (!failed.load(std::memory_order_relaxed)) fail("unknown error");
            }
            try {
                close_all();
            } catch (...) {
            }
        }
        ctx.stop();
    }
};

server::server(settings s, frame_store store, std::function<void(const std::string&)> warn, server_hooks hooks)
    : server(std::move(s), std::move(store), std::move(warn), explore_session{}, std::move(hooks)) {}

server::server(settings s, frame_store store, std::function<void(const std::string&)> warn, explore_session session,
               server_hooks hooks)
    : impl_(std::make_unique<impl>(std::move(s), std::move(store), std::move(warn), std::move(hooks))) {
    impl& m = *impl_;
    if (session.render) {
        m.current = session.initial;
        m.explore.emplace(std::move(session));
    }
    m.ep.clear_access_channels(websocketpp::log::alevel::all);
    m.ep.clear_error_channels(websocketpp::log::elevel::all);
    m.ep.init_asio(&m.ctx);
    const long idle_ms = static_cast<long>(m.cfg.idle_timeout.count());
    m.ep.set_open_handshake_timeout(idle_ms);
    m.ep.set_close_handshake_timeout(1000);
    // GET only: no request has a body; explore's POST /api/keyframes has a small JSON one.
    m.ep.set_max_http_body_size(m.explore ? 4096 : 0);
    m.ep.set_max_message_size(4096);  // the live view's page sends nothing, explore's page a view change
    m.ep.set_listen_backlog(m.cfg.max_connections);
    m.ep.set_tcp_pre_init_handler([&m](hdl_t h) { m.on_accept(h); });
    m.ep.set_http_handler([&m](hdl_t h) { m.on_http(h); });
    m.ep.set_validate_handler([&m](hdl_t h) { return m.on_validate(h); });
    m.ep.set_open_handler([&m](hdl_t h) { m.on_open(h); });
    m.ep.set_pong_handler([&m](hdl_t h, std::string) { m.heard(h); });
    m.ep.set_message_handler([&m](hdl_t h, endpoint::message_ptr msg) { m.on_message(h, std::move(msg)); });

    websocketpp::lib::error_code ec;
    asio::error_code aec;
    const auto address = asio::ip::make_address(m.cfg.address, aec);
    const std::string where = m.cfg.address + ":" + std::to_string(m.cfg.port);
    if (aec) throw tvvr::error("--serve " + where + ": not a numeric address");
    m.ep.listen(asio::ip::tcp::endpoint(address, m.cfg.port), ec);
    if (!ec) m.ep.start_accept(ec);
    if (ec) throw tvvr::error("--serve " + where + ": cannot listen: " + ec.message());
    m.port = m.ep.get_local_endpoint(aec).port();
    if (aec) throw tvvr::error("--serve " + where + ": " + aec.message());
    m.arm_sweep();
    m.thread = std::thread([&m] { m.loop(); });
}

server::~server() { stop(); }

std::uint16_t server::port() const { return impl_->port; }

std::string server::url() const { return page_url(impl_->cfg.address, impl_->port, impl_->cfg.token); }

server::stats server::statistics() const {
    stats s;
    s.most_buffered = impl_->most_buffered.load(std::memory_order_relaxed);
    s.largest_message = impl_->largest_message.load(std::memory_order_relaxed);
    s.frames_skipped = impl_->frames_skipped.load(std::memory_order_relaxed);
    s.views_sent = impl_->views_sent.load(std::memory_order_relaxed);
    s.views_superseded = impl_->views_superseded.load(std::memory_order_relaxed);
    return s;
}

bool server::failed() const { return impl_->failed.load(std::memory_order_acquire); }

void server::publish(const metrics::frame_record& row, tvvr::image image) {
    impl& m = *impl_;
    if (m.failed.load(std::memory_order_acquire)) return;
    update u;
    u.rows.push_back(row);
    if (image.width > 0) {
        u.image = std::move(image);
        u.image_step = row.frame;  // the frame's number (its file's), as frame_store keys it
    }
    if (m.slot.put(std::move(u), merge)) asio::post(m.ctx, [&m] { m.drain(); });
}

void server::finish() {
    impl& m = *impl_;
    if (m.failed.load(std::memory_order_acquire)) return;
    update u;
    u.finished = true;
    if (m.slot.put(std::move(u), merge)) asio::post(m.ctx, [&m] { m.drain(); });
}

void server::deliver_view(std::uint64_t ticket, tvvr::image image) {
    impl& m = *impl_;
    if (m.failed.load(std::memory_order_acquire)) return;
    std::vector<view_delivery> d;
    d.push_back({ticket, std::move(image), {}});
    if (m.deliveries.put(std::move(d), merge_deliveries)) asio::post(m.ctx, [&m] { m.drain_views(); });
}

void server::end_serving() {
    impl& m = *impl_;
    asio::post(m.ctx, [&m] { m.close_all(); });
}

void server::deliver_view_error(std::uint64_t ticket, std::string why) {
    impl& m = *impl_;
    if (m.failed.load(std::memory_order_acquire)) return;
    std::vector<view_delivery> d;
    d.push_back({ticket, tvvr::image(), std::move(why)});
    if (m.deliveries.put(std::move(d), merge_deliveries)) asio::post(m.ctx, [&m] { m.drain_views(); });
}

int server::caught_signal() const { return impl_->caught.load(std::memory_order_relaxed); }

void server::stop() {
    impl& m = *impl_;
    if (m.stopping.exchange(true, std::memory_order_relaxed)) return;
    asio::post(m.ctx, [&m] { m.close_all(); });
    if (m.thread.joinable()) m.thread.join();
}

void server::serve_until_signal() {
    impl& m = *impl_;
    asio::post(m.ctx, [&m] {
        if (m.closing) return;
        m.signals.emplace(m.ctx, SIGINT, SIGTERM);
        // A closed terminal or ssh session ends the serving like SIGTERM (app/signals.cpp does
        // the same for a run), unless SIGHUP was ignored when tvvr started (nohup).
        struct sigaction hup {};
        if (::sigaction(SIGHUP, nullptr, &hup) == 0 && hup.sa_handler != SIG_IGN) m.signals->add(SIGHUP);
        m.signals->async_wait([&m](const asio::error_code& ec, int sig) {
            if (ec) return;
            m.caught.store(sig, std::memory_order_relaxed);
            m.close_all();
        });
    });
    if (m.thread.joinable()) m.thread.join();
    stop();
}

}  // namespace tvvr::serve
