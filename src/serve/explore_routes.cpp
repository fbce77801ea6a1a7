// tvvr explore's routes of the live view's server: GET /api/explore and /api/view, the
// keyframes and the camera path, view changes over /ws, and the views the host delivers.
#include "serve/server_impl.hpp"

#include "common/error.hpp"
#include "output/frame.hpp"

namespace tvvr::serve {

using namespace detail;

std::uint64_t server::impl::ask(const view_params& v, bool answer) {
    const std::uint64_t ticket = next_ticket++;
    asked.push_back({ticket, v, clock::now()});
    while (asked.size() > views_remembered) asked.pop_front();
    if (const std::uint64_t dropped = explore->render(ticket, v, answer)) std::erase(in_host, dropped);
    return ticket;
}

server::impl::client* server::impl::steering_client() {
    if (steering.expired()) return nullptr;
    for (auto& c : clients)
        if (same_connection(c.hdl, steering)) return &c;
    return nullptr;
}

std::size_t server::impl::in_flight() {
    std::size_t n = in_host.size() + in_encoder.size();
    if (const client* s = steering_client(); s && s->acks) n += s->unacked.size() + (s->held_png ? 1 : 0);
    return n;
}

void server::impl::ask_waiting() {
    if (!waiting_push || closing) return;
    if (in_flight() >= window_frames) return arm_ack_timer();
    const view_params v = *waiting_push;
    waiting_push.reset();
    in_host.push_back(ask(v, false));
}

void server::impl::arm_ack_timer() {
    const client* s = steering_client();
    if (ack_timer_armed || !s || !s->acks || s->unacked.empty()) return;  // nothing owed by it: the host will deliver
    ack_timer_armed = true;
    ack_timer.expires_at(s->owed_since + cfg.ack_wait);
    ack_timer.async_wait([this](const asio::error_code& ec) {
        ack_timer_armed = false;
        if (!ec) on_ack_timer();
    });
}

void server::impl::on_ack_timer() {
    if (closing || !waiting_push) return;
    client* s = steering_client();
    if (!s || !s->acks || s->unacked.empty()) return ask_waiting();
    if (clock::now() < s->owed_since + cfg.ack_wait) return arm_ack_timer();  // it acknowledged since
    // It stopped acknowledging: from now on its frames are released once written, as for a
    // client that never acknowledged, until it acknowledges again.
    acks_given_up.fetch_add(1, std::memory_order_relaxed);
    s->acks = false;
    s->unacked.clear();
    if (s->held_png) {
        const png_bytes png = std::move(s->held_png);
        const std::string head = std::move(s->held_head);
        s->held_png = nullptr;
        s->held_head.clear();
        push_to(*s, s->held_ticket, head, png);
    }
    ask_waiting();
}

void server::impl::on_ws_close(hdl_t h) {
    std::erase_if(clients, [&h](const client& c) { return same_connection(c.hdl, h); });
    if (same_connection(steering, h)) steering.reset();
    prune();
    ask_waiting();
}

void server::impl::answer_explore(const connection_ptr& con, const route& r, std::string_view target) {
    const std::string& method = con->get_request().get_method();
    switch (r.kind) {
        case route_kind::api_explore:
            return reply(con, http_status::ok, session_json(*explore, current, path_keys(keys).size()), "application/json");
        case route_kind::api_view: {
            const view_parse p = parse_view_query(target, current, explore->limits);
            if (!p.view) return reply(con, http_status::bad_request, p.error + "\n");
            current = *p.view;
            if (con->defer_http_response()) return reply(con, http_status::internal_server_error, "cannot defer the answer\n");
            waiting_push.reset();  // older than this view, whose frame goes to the WebSockets too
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

void server::impl::on_message(hdl_t h, endpoint::message_ptr msg) {
    if (!explore || closing || msg->get_opcode() != websocketpp::frame::opcode::text) return;
    if (const std::optional<std::uint64_t> got = parse_ack_json(msg->get_payload())) return on_ack(h, *got);
    const view_parse p = parse_view_json(msg->get_payload(), current, explore->limits);
    if (!p.view) {
        (void)send_text_bounded(h, error_json(p.error));
        return;
    }
    current = *p.view;
    steering = h;
    waiting_push = current;  // latest-wins: replaces one still waiting for the window
    ask_waiting();
}

void server::impl::drain_views() {
    std::optional<std::vector<view_delivery>> got = deliveries.take();
    if (!got || closing) return;
    const clock::time_point took = clock::now();
    most_views_held.store(std::max(most_views_held.load(std::memory_order_relaxed), got->size()), std::memory_order_relaxed);
    // The one frame pushed: the newest rendered and not yet pushed. An older one of the same batch
    // is stale when the WebSockets could have it, so its PNG is made only when an HTTP request
    // waits for it.
    prune();
    std::uint64_t push_ticket = 0;
    if (!clients.empty())
        for (const view_delivery& d : *got)
            if (d.error.empty() && d.image.width > 0 && d.ticket > last_pushed) push_ticket = std::max(push_ticket, d.ticket);
    encode_batch batch;
    for (const view_delivery& d : *got) {  // out of the host: the push goes on to the encoder
        std::erase(in_host, d.ticket);
        for (const std::uint64_t t : d.replaced) std::erase(in_host, t);
    }
    for (view_delivery& d : *got) {
        const auto waiting = waiting_views.find(d.ticket);
        asio::error_code ec;
        const connection_ptr con = waiting == waiting_views.end() ? nullptr : waiting->second;
        if (!d.error.empty()) {
            if (con) {
                waiting_views.erase(waiting);
                reply(con, http_status::internal_server_error, d.error + "\n");
                con->send_http_response(ec);
            }
            const std::string msg = error_json(d.error);
            for (const auto& c : clients) (void)send_text_bounded(c.hdl, msg);
            continue;
        }
        if (d.image.width == 0) {
            if (!con) continue;
            waiting_views.erase(waiting);
            views_superseded.fetch_add(1, std::memory_order_relaxed);
            con->append_header("Retry-After", "0");
            reply(con, http_status::service_unavailable, "a newer view replaced this one before it was rendered\n");
            con->send_http_response(ec);
            continue;
        }
        const bool push = d.ticket == push_ticket;
        if (!con && !push) continue;
        encode_job job{d.ticket, std::move(d.image), con != nullptr, push, std::nullopt, timing_of(d, took)};
        if (push)
            for (const auto& a : asked)
                if (a.ticket == d.ticket) job.view = a.view;
        if (push) batch.push = std::move(job);
        else batch.answers.push_back(std::move(job));
    }
    std::uint64_t newest_delivered = 0;
    for (const view_delivery& d : *got) newest_delivered = std::max(newest_delivered, d.ticket);
    while (!asked.empty() && asked.front().ticket <= newest_delivered) asked.pop_front();
    if (batch.push) in_encoder.push_back(batch.push->ticket);
    if (!batch.answers.empty() || batch.push)
        if (encodes.put(std::move(batch), merge_encodes)) asio::post(encoder_ctx, [this] { encode_waiting(); });
    ask_waiting();
}

void server::impl::encode_waiting() {
    std::optional<encode_batch> b = encodes.take();
    if (!b) return;
    std::vector<encode_job> jobs = std::move(b->answers);
    if (b->push) jobs.push_back(std::move(*b->push));
    for (encode_job& j : jobs) {
        const clock::time_point start = clock::now();
        png_bytes png;
        std::string why;
        try {
            const auto bytes = output::encode_png(j.image, explore->background);
            png = std::make_shared<const std::string>(reinterpret_cast<const char*>(bytes.data()), bytes.size());
        } catch (const tvvr::error& e) {
            why = e.what();
        } catch (const std::bad_alloc&) {
            why = "not enough memory for encoding the view's PNG";
        }
        j.image = tvvr::image();  // its pixels are not needed any more: freed here, not on the server's thread
        j.timing.encode = std::chrono::duration<double, std::milli>(clock::now() - start).count();
        frames_encoded.fetch_add(1, std::memory_order_relaxed);
        asio::post(ctx, [this, t = j.ticket, a = j.answer, p = j.push, png, why, v = std::move(j.view), tm = j.timing] {
            finish_view(t, a, p, png, why, v, tm);
        });
    }
}

void server::impl::finish_view(std::uint64_t ticket, bool answer, bool push, const png_bytes& png, const std::string& why,
                               const std::optional<view_params>& view, const view_timing& timing) {
    if (closing) return;
    // Encoded (one encoder: in order); an older push still listed was replaced before it was
    // encoded. Out of the encoder either way: pushed below, or left.
    std::erase_if(in_encoder, [ticket](std::uint64_t t) { return t <= ticket; });
    if (answer) {
        if (const auto waiting = waiting_views.find(ticket); waiting != waiting_views.end()) {
            const connection_ptr con = waiting->second;
            waiting_views.erase(waiting);
            asio::error_code ec;
            if (!png) {
                reply(con, http_status::internal_server_error, why + "\n");
            } else {
                views_sent.fetch_add(1, std::memory_order_relaxed);
                con->append_header("X-View-Ticket", std::to_string(ticket));
                con->append_header("Server-Timing", server_timing_header(timing));
                reply(con, http_status::ok, *png, "image/png");
            }
            con->send_http_response(ec);
        }
    }
    if (push && png && ticket > last_pushed) {
        last_pushed = ticket;
        const std::string head = pushed_view_json(ticket, view, &timing);
        prune();
        for (auto& c : clients) push_to(c, ticket, head, png);
    }
    ask_waiting();
}

void server::impl::push_to(client& c, std::uint64_t ticket, const std::string& head, const png_bytes& png) {
    if (c.acks && c.unacked.size() >= unacked_limit(same_connection(c.hdl, steering))) {
        c.held_ticket = ticket;
        c.held_head = head;
        c.held_png = png;
        frames_held.fetch_add(1, std::memory_order_relaxed);
        return;
    }
    asio::error_code ec;
    const connection_ptr con = ep.get_con_from_hdl(c.hdl, ec);
    if (!con || con->get_state() != websocketpp::session::state::open) return;
    if (con->get_buffered_amount() > cfg.client_buffer_bytes) {
        frames_skipped.fetch_add(1, std::memory_order_relaxed);
        return;
    }
    ec = con->send(head, websocketpp::frame::opcode::text);
    if (!ec) ec = con->send(png->data(), png->size(), websocketpp::frame::opcode::binary);
    if (!ec) {
        views_sent.fetch_add(1, std::memory_order_relaxed);
        if (c.acks) {
            if (c.unacked.empty()) c.owed_since = clock::now();
            c.unacked.push_back(ticket);
        }
    }
    largest_message.store(std::max(largest_message.load(std::memory_order_relaxed), png->size()), std::memory_order_relaxed);
    most_buffered.store(std::max(most_buffered.load(std::memory_order_relaxed), con->get_buffered_amount()),
                        std::memory_order_relaxed);
}

void server::impl::on_ack(const hdl_t& h, std::uint64_t ticket) {
    prune();
    for (auto& c : clients) {
        if (!same_connection(c.hdl, h)) continue;
        c.acks = true;
        c.owed_since = clock::now();
        // An acknowledgement covers the frames pushed before (a client may draw only the newest);
        // one of an older frame than those on their way releases only what it covers.
        std::erase_if(c.unacked, [ticket](std::uint64_t t) { return t <= ticket; });
        if (c.held_png && c.unacked.size() < unacked_limit(same_connection(c.hdl, steering))) {
            const png_bytes png = std::move(c.held_png);
            const std::string head = std::move(c.held_head);
            c.held_png = nullptr;
            c.held_head.clear();
            push_to(c, c.held_ticket, head, png);
        }
        break;
    }
    ask_waiting();
}

view_timing server::impl::timing_of(const view_delivery& d, clock::time_point took) const {
    auto ms = [](clock::time_point a, clock::time_point b) {
        return a == clock::time_point{} || b == clock::time_point{} || b < a ? 0.0
                                                                           : std::chrono::duration<double, std::milli>(b - a).count();
    };
    clock::time_point asked_at{};
    for (const auto& a : asked)
        if (a.ticket == d.ticket) asked_at = a.at;
    view_timing t;
    t.wait = ms(asked_at, d.when.taken);
    t.read = ms(d.when.taken, d.when.sent);
    t.render = ms(d.when.sent, d.when.assembled);
    t.handoff = ms(d.when.assembled, took);
    return t;
}

bool server::impl::send_text_bounded(const hdl_t& h, const std::string& text) {
    asio::error_code ec;
    const connection_ptr con = ep.get_con_from_hdl(h, ec);
    if (!con || con->get_state() != websocketpp::session::state::open) return false;
    if (con->get_buffered_amount() > cfg.client_buffer_bytes) return false;
    ec = con->send(text, websocketpp::frame::opcode::text);
    most_buffered.store(std::max(most_buffered.load(std::memory_order_relaxed), con->get_buffered_amount()), std::memory_order_relaxed);
    return !ec;
}

void server::deliver_view(std::uint64_t ticket, tvvr::image image, bool answer, view_clock when) {
    impl& m = *impl_;
    if (m.failed.load(std::memory_order_acquire)) return;
    std::vector<view_delivery> d;
    d.push_back({ticket, std::move(image), {}, answer, when, {}});
    if (m.deliveries.put(std::move(d), merge_deliveries)) asio::post(m.ctx, [&m] { m.drain_views(); });
}

void server::deliver_view_error(std::uint64_t ticket, std::string why) {
    impl& m = *impl_;
    if (m.failed.load(std::memory_order_acquire)) return;
    std::vector<view_delivery> d;
    d.push_back({ticket, tvvr::image(), std::move(why), true, {}, {}});
    if (m.deliveries.put(std::move(d), merge_deliveries)) asio::post(m.ctx, [&m] { m.drain_views(); });
}

}  // namespace tvvr::serve
