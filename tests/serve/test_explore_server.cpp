// tvvr explore's server alone, in the test's process: the test plays the host and answers the
// views by hand, so it can replace a view before it is rendered, keep the server's thread busy
// while frames arrive, or flood a WebSocket that never reads (the same binary's explore tests,
// through the real build/tvvr, are in test_explore.cpp).
#include <boost/test/unit_test.hpp>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <functional>
#include <future>
#include <mutex>
#include <optional>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "client.hpp"
#include "server_helpers.hpp"
#include "serve/explore.hpp"
#include "support/temp_dir.hpp"

using tvvr::test::get;
using tvvr::test::ws_client;

namespace {

// A session of 4 steps (times 0..3) and the one map "vorticity", for the tests that run the
// server alone in their process and play the host themselves; `render` is the test's.
tvvr::serve::explore_session in_process_session(
    std::function<std::uint64_t(std::uint64_t ticket, const tvvr::serve::view_params& v, bool answer)> render) {
    tvvr::serve::explore_session session;
    session.initial.tf = "vorticity";
    session.limits.steps = 4;
    session.limits.step_times = {0, 1, 2, 3};
    session.limits.tf_names = {"vorticity"};
    session.render = std::move(render);
    return session;
}

// A session whose host counts the views asked of it and renders none: the test delivers frames.
tvvr::serve::explore_session counting_session(std::atomic<int>& asked) {
    return in_process_session([&asked](std::uint64_t, const tvvr::serve::view_params&, bool) -> std::uint64_t {
        ++asked;
        return 0;
    });
}

// The test as a host that renders when the test says: it records the views asked for (ticket and
// view), and the test delivers them, a frame each, when it chooses.
struct recording_host {
    std::mutex m;
    std::vector<std::pair<std::uint64_t, tvvr::serve::view_params>> asked;
    std::size_t count() {
        const std::lock_guard l(m);
        return asked.size();
    }
    std::pair<std::uint64_t, tvvr::serve::view_params> at(std::size_t i) {
        const std::lock_guard l(m);
        return asked.at(i);
    }
    tvvr::serve::explore_session session() {
        return in_process_session([this](std::uint64_t ticket, const tvvr::serve::view_params& v, bool) -> std::uint64_t {
            const std::lock_guard l(m);
            asked.emplace_back(ticket, v);
            return 0;
        });
    }
};

// A pushed frame read from a WebSocket: its head's ticket and azimuth (the PNG after it).
struct pushed {
    std::uint64_t ticket = 0;
    double azimuth = 0;
};
pushed next_frame(ws_client& c) {
    const auto head = nlohmann::json::parse(c.next().payload);
    BOOST_REQUIRE(head["type"] == "view");
    BOOST_REQUIRE(c.next().opcode == 2);
    return {head["ticket"].get<std::uint64_t>(), head.contains("view") && head["view"].is_object() ? head["view"]["azimuth"].get<double>() : -1.0};
}

std::string view_change(int azimuth) { return R"({"type":"view","azimuth":)" + std::to_string(azimuth) + "}"; }
std::string ack(std::uint64_t ticket) { return R"({"type":"got","ticket":)" + std::to_string(ticket) + "}"; }

// Whether the server has taken the view change of this azimuth (the session's current view shows it).
bool taken(std::uint16_t port, int azimuth) {
    return tvvr::test::server::eventually([&] {
        return nlohmann::json::parse(get(port, "/api/explore").body)["view"]["azimuth"] == static_cast<double>(azimuth);
    });
}

}  // namespace

BOOST_AUTO_TEST_SUITE(explore_server)

BOOST_AUTO_TEST_CASE(a_view_replaced_before_it_was_rendered_gets_503_and_the_rendered_one_its_png) {
    using namespace tvvr::test::server;
    std::mutex m;
    std::vector<std::pair<std::uint64_t, bool>> asked;  // ticket, answer
    auto session = in_process_session([&](std::uint64_t ticket, const tvvr::serve::view_params&, bool answer) -> std::uint64_t {
        const std::lock_guard l(m);
        asked.emplace_back(ticket, answer);
        return 0;
    });
    session.initial.width = 8;
    session.initial.height = 6;
    warnings warn;
    tvvr::serve::server srv(loopback(), tvvr::serve::frame_store(two_groups(0), 1 << 20), warn.sink(), std::move(session));
    const std::uint16_t port = srv.port();
    auto count = [&] {
        const std::lock_guard l(m);
        return asked.size();
    };
    tvvr::test::http_response first, second;
    std::thread a([&] { first = get(port, "/api/view?step=1"); });
    BOOST_REQUIRE(eventually([&] { return count() == 1; }));
    std::thread b([&] { second = get(port, "/api/view?step=2"); });
    BOOST_REQUIRE(eventually([&] { return count() == 2; }));
    srv.deliver_view(asked[0].first, tvvr::image());               // replaced by the second before it was rendered
    srv.deliver_view(asked[1].first, solid(8, 6, 0.0f, 1.0f, 0.0f));  // rendered
    a.join();
    b.join();
    BOOST_TEST(asked[0].second);
    BOOST_TEST(asked[1].second);
    BOOST_TEST(first.status == 503);
    BOOST_TEST(first.body == "a newer view replaced this one before it was rendered\n");
    BOOST_TEST(first.header("Retry-After") == "0");
    BOOST_TEST(second.status == 200);
    tvvr::test::temp_dir tmp;
    std::ofstream(tmp / "v.png", std::ios::binary) << second.body;
    const auto px = tvvr::output::read_png(tmp / "v.png");
    BOOST_TEST(px.width == 8);
    BOOST_TEST(px.rgb[0] == 0);
    BOOST_TEST(px.rgb[1] == 255);
    BOOST_TEST(srv.statistics().views_superseded == 1u);
    // A WebSocket's view change asks without an answer waiting; the current view follows it.
    ws_client ws(port, "/ws");
    ws.send_text(R"({"type":"view","step":3,"azimuth":12})");
    BOOST_REQUIRE(eventually([&] { return count() == 3; }));
    BOOST_TEST(!asked[2].second);
    const auto info = nlohmann::json::parse(get(port, "/api/explore").body);
    BOOST_TEST(info["view"]["step"] == 3);
    BOOST_TEST(info["view"]["azimuth"] == 12.0);
    srv.deliver_view(asked[2].first, solid(8, 6, 1.0f, 0.0f, 0.0f));
    const auto head = ws.next();
    BOOST_TEST(nlohmann::json::parse(head.payload)["view"]["azimuth"] == 12.0);
    BOOST_TEST(ws.next().opcode == 2);
    ws.send_text(R"({"step":"x"})");
    BOOST_TEST(nlohmann::json::parse(ws.next().payload)["type"] == "error");
    BOOST_TEST(warn.count() == 0u);
}

// The server's thread kept busy (a request's hook blocks it) while the host delivers 1000 frames of
// views that are only pushed: the server holds one of them, and the first frame pushed once it
// is free is the newest; none of the 999 older ones is encoded or sent.
BOOST_AUTO_TEST_CASE(frames_delivered_while_the_server_is_busy_are_held_one_at_a_time_and_only_the_newest_is_pushed) {
    using namespace tvvr::test::server;
    std::atomic<int> asked{0};
    auto session = counting_session(asked);
    std::promise<void> release;
    const std::shared_future<void> released = release.get_future().share();
    std::atomic<bool> blocked{false};
    tvvr::serve::server_hooks hooks;
    hooks.on_request = [&](const std::string& target) {
        if (target != "/api/run") return;
        blocked = true;
        released.wait();
    };
    warnings warn;
    tvvr::serve::server srv(loopback(), tvvr::serve::frame_store(two_groups(0), 1 << 20), warn.sink(), std::move(session), hooks);
    const std::uint16_t port = srv.port();
    ws_client ws(port, "/ws");
    BOOST_REQUIRE(ws.status() == 101);
    ws.send_text(R"({"type":"view","azimuth":5})");  // once it is asked for, the server has the WebSocket
    BOOST_REQUIRE(eventually([&] { return asked == 1; }));
    std::thread busy([&] { (void)get(port, "/api/run"); });
    BOOST_REQUIRE(eventually([&] { return blocked.load(); }));
    for (int i = 0; i < 1000; ++i) srv.deliver_view(1000 + static_cast<std::uint64_t>(i), solid(64, 64, i / 1000.0f, 0, 0), false);
    release.set_value();
    busy.join();
    const auto head = nlohmann::json::parse(ws.next().payload);
    BOOST_TEST(head["type"] == "view");
    BOOST_TEST(head["ticket"] == 1999);
    BOOST_TEST(head.contains("timing"));
    BOOST_TEST(ws.next().opcode == 2);
    BOOST_TEST(srv.statistics().most_views_held == 1u);
    BOOST_TEST(warn.count() == 0u);
}

// A WebSocket that sends 50000 bad view changes and never reads: the error lines it is owed stop
// at its send-buffer limit instead of queueing in the server without end.
BOOST_AUTO_TEST_CASE(a_websocket_that_sends_bad_view_changes_and_never_reads_costs_at_most_its_send_buffer) {
    using namespace tvvr::test::server;
    std::atomic<int> asked{0};
    auto session = counting_session(asked);
    warnings warn;
    tvvr::serve::settings s = loopback();
    s.client_buffer_bytes = 64 << 10;
    tvvr::serve::server srv(s, tvvr::serve::frame_store(two_groups(0), 1 << 20), warn.sink(), std::move(session));
    ws_client ws(srv.port(), "/ws");
    BOOST_REQUIRE(ws.status() == 101);
    int rcv = 4096;
    ::setsockopt(ws.tcp().socket().native_handle(), SOL_SOCKET, SO_RCVBUF, &rcv, sizeof rcv);
    for (int i = 0; i < 50000; ++i) ws.send_text(R"({"step":"x"})");
    ws.send_text(R"({"type":"view","azimuth":7})");  // taken after all the bad ones
    BOOST_REQUIRE(eventually([&] { return asked == 1; }));
    const auto st = srv.statistics();
    BOOST_TEST_MESSAGE("50000 bad changes, never read: " << st.most_buffered << " bytes buffered at most");
    BOOST_TEST(st.most_buffered > 0u);
    BOOST_TEST(st.most_buffered <= s.client_buffer_bytes + 4096, st.most_buffered << " bytes buffered");
    BOOST_TEST(warn.count() == 0u);
}

// The credit window: a steering WebSocket that acknowledges frames has at most two frames in
// flight (asked of the host, encoded, or pushed and not acknowledged); the views it sends while
// the window is full wait in the server, the newest only, and go to the host as a frame leaves it.
// A view change sent while two frames are in flight sees those two arrive, then its own.
BOOST_AUTO_TEST_CASE(a_steering_client_that_acknowledges_only_when_told_sees_at_most_two_older_frames_after_a_view_change_then_the_newest) {
    using namespace tvvr::test::server;
    recording_host host;
    warnings warn;
    tvvr::serve::server srv(loopback(), tvvr::serve::frame_store(two_groups(0), 1 << 20), warn.sink(), host.session());
    const std::uint16_t port = srv.port();
    auto deliver = [&](std::size_t i) { srv.deliver_view(host.at(i).first, solid(16, 16, 0.5f, 0, 0), false); };
    ws_client steer(port, "/ws");
    BOOST_REQUIRE(steer.status() == 101);
    steer.send_text(view_change(1));
    BOOST_REQUIRE(eventually([&] { return host.count() == 1; }));
    deliver(0);
    const pushed first = next_frame(steer);
    BOOST_TEST(first.azimuth == 1.0);
    steer.send_text(ack(first.ticket));  // from now on it acknowledges: it gates the host
    // Two views go to the host; of the seven after them only the newest is kept, waiting.
    for (int az = 2; az <= 10; ++az) steer.send_text(view_change(az));
    BOOST_REQUIRE(taken(port, 10));
    BOOST_TEST(host.count() == 3u);
    BOOST_TEST(host.at(1).second.azimuth == 2.0);
    BOOST_TEST(host.at(2).second.azimuth == 3.0);
    // The view change (azimuth 20) is sent with those two in flight: it waits.
    steer.send_text(view_change(20));
    BOOST_REQUIRE(taken(port, 20));
    BOOST_TEST(host.count() == 3u);
    // Both come, pushed as they come (two unacknowledged is the window); nothing more is asked.
    // (One delivered at a time: two delivered together would be one frame, the newer.)
    int older = 0;
    deliver(1);
    const pushed a = next_frame(steer);
    deliver(2);
    const pushed b = next_frame(steer);
    older += a.azimuth < 20;
    older += b.azimuth < 20;
    BOOST_TEST(a.azimuth == 2.0);
    BOOST_TEST(b.azimuth == 3.0);
    BOOST_TEST(host.count() == 3u);
    BOOST_TEST(!steer.tcp().readable_within(300));
    // An acknowledgement of the newer covers both: the view waiting goes to the host, the newest.
    steer.send_text(ack(b.ticket));
    BOOST_REQUIRE(eventually([&] { return host.count() == 4; }));
    BOOST_TEST(host.at(3).second.azimuth == 20.0);
    deliver(3);
    const pushed c = next_frame(steer);
    BOOST_TEST(c.azimuth == 20.0);
    BOOST_TEST(older <= 2);
    BOOST_TEST(srv.statistics().frames_held == 0u);  // the window kept every frame out of the hold
    BOOST_TEST(warn.count() == 0u);
}

// A WebSocket that never acknowledges (a page from before acknowledgements) gets frames as
// before, released once written: the window then holds only the frames asked of the host and
// being encoded, so the host never has more than two views of it, and the last view comes.
BOOST_AUTO_TEST_CASE(a_client_that_never_acknowledges_gets_frames_with_at_most_two_views_at_the_host_and_the_last_view_comes) {
    using namespace tvvr::test::server;
    std::mutex m;
    std::vector<std::pair<std::uint64_t, double>> asked;
    std::size_t delivered = 0, most_outstanding = 0;
    auto session = in_process_session([&](std::uint64_t ticket, const tvvr::serve::view_params& v, bool) -> std::uint64_t {
        const std::lock_guard l(m);
        asked.emplace_back(ticket, v.azimuth);
        most_outstanding = std::max(most_outstanding, asked.size() - delivered);
        return 0;
    });
    warnings warn;
    tvvr::serve::server srv(loopback(), tvvr::serve::frame_store(two_groups(0), 1 << 20), warn.sink(), std::move(session));
    const std::uint16_t port = srv.port();
    std::atomic<bool> stop{false};
    std::thread renderer([&] {  // delivers every view asked for, as it comes
        while (!stop) {
            std::optional<std::uint64_t> t;
            {
                const std::lock_guard l(m);
                if (delivered < asked.size()) t = asked[delivered++].first;
            }
            if (t) srv.deliver_view(*t, solid(16, 16, 0.25f, 0, 0), false);
            else std::this_thread::sleep_for(std::chrono::milliseconds(1));
        }
    });
    ws_client old(port, "/ws");
    BOOST_REQUIRE(old.status() == 101);
    std::vector<pushed> frames;
    std::string bad;  // what the reader found wrong (no Boost.Test assertion off the test's thread)
    std::thread reader([&] {
        try {
            for (;;) {
                const auto head = nlohmann::json::parse(old.next().payload);
                if (head["type"] != "view" || old.next().opcode != 2) {
                    bad = head.dump();
                    return;
                }
                frames.push_back({head["ticket"].get<std::uint64_t>(), head["view"]["azimuth"].get<double>()});
                if (frames.back().azimuth == 300.0) return;
            }
        } catch (const std::exception& e) {
            bad = e.what();
        }
    });
    for (int az = 1; az <= 300; ++az) old.send_text(view_change(az));
    reader.join();
    stop = true;
    renderer.join();
    BOOST_TEST_MESSAGE("300 view changes, never acknowledged: " << asked.size() << " asked of the host, " << frames.size()
                                                                 << " frames read");
    BOOST_TEST(bad == "");
    BOOST_REQUIRE(frames.size() >= 1u);
    BOOST_TEST(frames.back().azimuth == 300.0);
    BOOST_TEST(most_outstanding <= 2u);
    for (std::size_t i = 1; i < frames.size(); ++i) BOOST_TEST(frames[i].ticket > frames[i - 1].ticket);
    BOOST_TEST(srv.statistics().acks_given_up == 0u);
    BOOST_TEST(warn.count() == 0u);
}

// A steering WebSocket that acknowledged once and then stops (a background tab) holds the window
// only for ack_wait: then it counts as one that never acknowledges, the waiting view goes to the
// host, and a second client gets its frame. A client that sends a view takes the steering: the
// first's unacknowledged frames do not hold its views at all.
BOOST_AUTO_TEST_CASE(a_steering_client_that_stops_acknowledging_holds_a_second_clients_frames_only_for_the_bounded_wait) {
    using namespace tvvr::test::server;
    recording_host host;
    warnings warn;
    tvvr::serve::settings s = loopback();
    s.ack_wait = std::chrono::milliseconds(300);
    tvvr::serve::server srv(s, tvvr::serve::frame_store(two_groups(0), 1 << 20), warn.sink(), host.session());
    const std::uint16_t port = srv.port();
    auto deliver = [&](std::size_t i) { srv.deliver_view(host.at(i).first, solid(16, 16, 0.5f, 0, 0), false); };
    ws_client stalled(port, "/ws"), other(port, "/ws");
    BOOST_REQUIRE(stalled.status() == 101);
    BOOST_REQUIRE(other.status() == 101);
    stalled.send_text(view_change(1));
    BOOST_REQUIRE(eventually([&] { return host.count() == 1; }));
    deliver(0);
    BOOST_TEST(next_frame(other).azimuth == 1.0);  // pushed to both: `other` is open in the server
    stalled.send_text(ack(next_frame(stalled).ticket));
    stalled.send_text(view_change(2));
    stalled.send_text(view_change(3));
    BOOST_REQUIRE(eventually([&] { return host.count() == 3; }));
    deliver(1);
    BOOST_TEST(next_frame(other).azimuth == 2.0);
    deliver(2);
    BOOST_TEST(next_frame(other).azimuth == 3.0);
    // Two frames pushed to it and never acknowledged: its next view waits, then goes after ack_wait.
    stalled.send_text(view_change(4));
    BOOST_REQUIRE(taken(port, 4));
    BOOST_REQUIRE(eventually([&] { return host.count() == 4; }));
    BOOST_TEST(srv.statistics().acks_given_up == 1u);
    BOOST_TEST(host.at(3).second.azimuth == 4.0);
    deliver(3);
    BOOST_TEST(next_frame(other).azimuth == 4.0);
    // It acknowledges again (gating again, two frames owed by it), stops, and `other` steers.
    for (double az : {2.0, 3.0, 4.0}) BOOST_TEST(next_frame(stalled).azimuth == az);  // 1 was read above
    stalled.send_text(ack(host.at(3).first));
    stalled.send_text(view_change(5));
    stalled.send_text(view_change(6));
    BOOST_REQUIRE(eventually([&] { return host.count() == 6; }));
    deliver(4);
    BOOST_TEST(next_frame(other).azimuth == 5.0);
    deliver(5);
    BOOST_TEST(next_frame(other).azimuth == 6.0);
    other.send_text(view_change(7));  // the new steering client: it has never acknowledged, nothing holds it
    BOOST_REQUIRE(eventually([&] { return host.count() == 7; }));
    BOOST_TEST(host.at(6).second.azimuth == 7.0);
    BOOST_TEST(srv.statistics().acks_given_up == 1u);
    BOOST_TEST(warn.count() == 0u);
}

// Two WebSockets: one watches and acknowledges the frames it reads slowly, one never does. While
// the watcher has a frame not acknowledged, the frames for it wait held, one, replaced by each
// newer one; its acknowledgement brings only the newest. The other gets every frame.
BOOST_AUTO_TEST_CASE(a_watcher_that_acknowledges_slowly_gets_only_the_newest_frame_after_each_acknowledgement_and_one_that_never_does_gets_every_frame) {
    using namespace tvvr::test::server;
    std::atomic<int> asked{0};
    auto session = counting_session(asked);
    warnings warn;
    tvvr::serve::server srv(loopback(), tvvr::serve::frame_store(two_groups(0), 1 << 20), warn.sink(), std::move(session));
    const std::uint16_t port = srv.port();
    ws_client slow(port, "/ws"), old(port, "/ws");
    BOOST_REQUIRE(slow.status() == 101);
    BOOST_REQUIRE(old.status() == 101);
    // A view change from each, once asked for, says that the server has it; `old` steers.
    slow.send_text(view_change(5));
    BOOST_REQUIRE(eventually([&] { return asked == 1; }));
    old.send_text(view_change(6));
    BOOST_REQUIRE(eventually([&] { return asked == 2; }));
    auto deliver = [&](std::uint64_t ticket) { srv.deliver_view(ticket, solid(16, 16, static_cast<float>(ticket % 7) / 7.0f, 0, 0), false); };
    deliver(10);  // before its first acknowledgement a client gets frames as they come
    BOOST_TEST(next_frame(slow).ticket == 10u);
    slow.send_text(ack(10));
    deliver(11);  // comes once the acknowledgement is taken (until then it is held)
    BOOST_TEST(next_frame(slow).ticket == 11u);
    const std::uint64_t held_before = srv.statistics().frames_held;
    // 11 not acknowledged: 12, 13 and 14 are held, each replacing the one before.
    for (std::uint64_t t = 12; t <= 14; ++t) {
        deliver(t);
        BOOST_REQUIRE(eventually([&] { return srv.statistics().frames_held == held_before + t - 11; }));
    }
    BOOST_TEST(!slow.tcp().readable_within(300));
    slow.send_text(ack(11));
    BOOST_TEST(next_frame(slow).ticket == 14u);
    BOOST_TEST(!slow.tcp().readable_within(300));
    // It stops acknowledging while 50 more frames come: one is held, not a queue of them.
    for (std::uint64_t t = 15; t < 65; ++t) {
        deliver(t);
        BOOST_REQUIRE(eventually([&] { return srv.statistics().frames_held == held_before + t - 11; }));
    }
    slow.send_text(ack(14));
    BOOST_TEST(next_frame(slow).ticket == 64u);
    BOOST_TEST(!slow.tcp().readable_within(300));
    // The client that never acknowledges got each of them, in order.
    for (std::uint64_t t = 10; t < 65; ++t) BOOST_TEST(next_frame(old).ticket == t);
    BOOST_TEST(!old.tcp().readable_within(100));
    BOOST_TEST(srv.statistics().frames_skipped == 0);
    BOOST_TEST(warn.count() == 0u);
}

// The pure rules, without a server.
BOOST_AUTO_TEST_CASE(a_view_query_keeps_what_it_leaves_out_and_decodes_only_the_maps_name) {
    tvvr::serve::view_limits limits;
    limits.steps = 5;
    limits.tf_names = {"vorticity", "Cool to Warm"};
    tvvr::serve::view_params current;
    current.tf = "vorticity";
    current.azimuth = 33;
    const auto p = tvvr::serve::parse_view_query("/api/view?token=x&step=4&tf=Cool%20to+Warm&range=-1,2e3", current, limits);
    BOOST_REQUIRE(p.view);
    BOOST_TEST(p.view->step == 4);
    BOOST_TEST(p.view->azimuth == 33);
    BOOST_TEST(p.view->tf == "Cool to Warm");
    BOOST_TEST(p.view->range->first == -1);
    BOOST_TEST(p.view->range->second == 2000);
    const auto back = tvvr::serve::parse_view_query("/api/view?range=data", *p.view, limits);
    BOOST_TEST(!back.view->range);
    limits.step_times = {0, 0.5, 1, 4, 8};
    const auto j = tvvr::serve::parse_view_json(R"({"time": 2.6, "zoom": 2})", current, limits);
    BOOST_REQUIRE(j.view);
    BOOST_TEST(j.view->step == 3);  // the step nearest that time
    BOOST_TEST(j.view->zoom == 2);
    BOOST_TEST(!tvvr::serve::parse_view_json(R"({"step": 1, "time": 1})", current, limits).view);
    BOOST_TEST(!tvvr::serve::parse_view_json(R"([1])", current, limits).view);
    BOOST_TEST(!tvvr::serve::parse_view_json(R"({"step": 1, "extra": 1})", current, limits).view);
    // An acknowledgement is {"type":"got","ticket":N} and nothing else.
    BOOST_TEST(tvvr::serve::parse_ack_json(R"({"type":"got","ticket":12})").value_or(0) == 12u);
    BOOST_TEST(!tvvr::serve::parse_ack_json(R"({"type":"got","ticket":-1})"));
    BOOST_TEST(!tvvr::serve::parse_ack_json(R"({"type":"got","ticket":3,"x":1})"));
    BOOST_TEST(!tvvr::serve::parse_ack_json(R"({"type":"view","azimuth":3})"));
}

BOOST_AUTO_TEST_SUITE_END()
