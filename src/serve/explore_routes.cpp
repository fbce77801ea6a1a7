// tvvr explore's routes of the live view's server: GET /api/explore and /api/view, the
// keyframes and the camera path, view changes over /ws, and the views the host delivers.
#include "serve/server_impl.hpp"

#include "output/frame.hpp"

namespace tvvr::serve {

using namespace detail;

std::uint64_t server::impl::ask(const view_params& v, bool answer) {
    const std::uint64_t ticket = next_ticket++;
    asked.emplace_back(ticket, v);
    while (asked.size() > views_remembered) asked.pop_front();
    explore->render(ticket, v, answer);
    return ticket;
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

void server::impl::drain_views() {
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

void server::deliver_view(std::uint64_t ticket, tvvr::image image) {
    impl& m = *impl_;
    if (m.failed.load(std::memory_order_acquire)) return;
    std::vector<view_delivery> d;
    d.push_back({ticket, std::move(image), {}});
    if (m.deliveries.put(std::move(d), merge_deliveries)) asio::post(m.ctx, [&m] { m.drain_views(); });
}

void server::deliver_view_error(std::uint64_t ticket, std::string why) {
    impl& m = *impl_;
    if (m.failed.load(std::memory_order_acquire)) return;
    std::vector<view_delivery> d;
    d.push_back({ticket, tvvr::image(), std::move(why)});
    if (m.deliveries.put(std::move(d), merge_deliveries)) asio::post(m.ctx, [&m] { m.drain_views(); });
}

}  // namespace tvvr::serve
