// The live view's server: websocketpp on standalone Asio, one thread, one io_context. The
// connections, the live view's routes and pushes, and the server's life; tvvr explore's routes
// are in explore_routes.cpp, the state both share in server_impl.hpp.
#include "serve/server_impl.hpp"

#include <charconv>
#include <csignal>

#include "common/error.hpp"
#include "output/frame.hpp"
#include "serve/assets.hpp"

namespace tvvr::serve {

using namespace detail;

void server::impl::prune() {
    std::erase_if(open, [](const open_connection& c) { return c.hdl.expired(); });
    std::erase_if(refused, [](const hdl_t& h) { return h.expired(); });
    std::erase_if(clients, [](const client& c) { return c.hdl.expired(); });
}

bool server::impl::is_refused(const hdl_t& h) const {
    for (const auto& r : refused)
        if (same_connection(r, h)) return true;
    return false;
}

void server::impl::on_accept(hdl_t h) {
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

void server::impl::heard(const hdl_t& h) {
    for (auto& c : open)
        if (same_connection(c.hdl, h)) c.heard = clock::now();
}

server::impl::refusal server::impl::check_host_and_origin(const connection_ptr& con) const {
    const std::string host = con->get_request_header("Host");
    if (host.empty()) return {http_status::bad_request, "a Host header is needed\n"};
    if (!host_ok(host, cfg.address, port))
        return {misdirected, "the Host header names another server: use localhost, 127.0.0.1, [::1] or the address the "
                             "live view is bound to, with its port\n"};
    if (!origin_ok(con->get_request_header("Origin"), host))
        return {http_status::forbidden, "another origin's page may not use the live view (its Origin is not the page's own)\n"};
    return {};
}

void server::impl::on_http(hdl_t h) {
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

png_bytes server::impl::png_for_push(int step) {
    if (step < 0) return nullptr;
    try {
        return store.png(step);
    } catch (const tvvr::error&) {
    } catch (const std::bad_alloc&) {
    }
    return nullptr;
}

void server::impl::answer(const connection_ptr& con, const route& r, std::string_view target) {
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

bool server::impl::on_validate(hdl_t h) {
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

void server::impl::on_open(hdl_t h) {
    heard(h);
    client c;
    c.hdl = h;
    clients.push_back(std::move(c));
    if (explore) return;  // explore's page asks for its views
    const int latest = store.latest_step();
    send_news(clients.back(), latest, png_for_push(latest));
}

void server::impl::send_news(client& c, int step, const png_bytes& png) {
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

png_bytes server::impl::send_out_held() {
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

void server::impl::drain() {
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

void server::impl::arm_sweep() {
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

void server::impl::close_all() {
    if (closing) return;
    closing = true;
    sweep.cancel();
    pace.cancel();
    ack_timer.cancel();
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

void server::impl::fail(const std::string& what) {
    warn("tvvr: the live view stopped after an error (the run goes on): " + what);
    failed.store(true, std::memory_order_release);
}

void server::impl::loop() {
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
    // No Nagle: a frame's last partial segment, and the small head message before it, would
    // otherwise wait for the client's (delayed) ACK of what went before.
    m.ep.set_socket_init_handler([](hdl_t, asio::ip::tcp::socket& s) {
        asio::error_code ignored;  // an option the socket refuses only costs latency
        s.set_option(asio::ip::tcp::no_delay(true), ignored);
    });
    m.ep.set_http_handler([&m](hdl_t h) { m.on_http(h); });
    m.ep.set_validate_handler([&m](hdl_t h) { return m.on_validate(h); });
    m.ep.set_open_handler([&m](hdl_t h) { m.on_open(h); });
    m.ep.set_pong_handler([&m](hdl_t h, std::string) { m.heard(h); });
    m.ep.set_message_handler([&m](hdl_t h, impl::endpoint::message_ptr msg) { m.on_message(h, std::move(msg)); });
    if (m.explore) m.ep.set_close_handler([&m](hdl_t h) { m.on_ws_close(h); });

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
    if (m.explore) {
        m.encoder_work.emplace(m.encoder_ctx.get_executor());
        m.encoder = std::thread([&m] {
            // encode_waiting catches what encoding throws; anything else ends the encoder only.
            try {
                m.encoder_ctx.run();
            } catch (const std::exception& e) {
                m.warn(std::string("tvvr: explore's PNG encoder stopped after an error: ") + e.what());
            }
        });
    }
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
    s.most_views_held = impl_->most_views_held.load(std::memory_order_relaxed);
    s.frames_held = impl_->frames_held.load(std::memory_order_relaxed);
    s.acks_given_up = impl_->acks_given_up.load(std::memory_order_relaxed);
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

void server::end_serving() {
    impl& m = *impl_;
    asio::post(m.ctx, [&m] { m.close_all(); });
}

int server::caught_signal() const { return impl_->caught.load(std::memory_order_relaxed); }

void server::stop() {
    impl& m = *impl_;
    if (m.stopping.exchange(true, std::memory_order_relaxed)) return;
    asio::post(m.ctx, [&m] { m.close_all(); });
    if (m.thread.joinable()) m.thread.join();
    // The encoder finishes the frame it encodes (what it posts back is never run) and ends.
    m.encoder_work.reset();
    if (m.encoder.joinable()) m.encoder.join();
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

