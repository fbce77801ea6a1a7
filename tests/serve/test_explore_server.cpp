// tvvr explore's server alone, in the test's process: the test plays the host and answers the
// views by hand, so it can replace a view before it is rendered, keep the server's thread busy
// while frames arrive, or flood a WebSocket that never reads (the same binary's explore tests,
// through the real build/tvvr, are in test_explore.cpp).
#include <boost/test/unit_test.hpp>

#include <atomic>
#include <cstdint>
#include <functional>
#include <future>
#include <mutex>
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
    std::function<void(std::uint64_t ticket, const tvvr::serve::view_params& v, bool answer)> render) {
    tvvr::serve::explore_session session;
    session.initial.tf = "vorticity";
    session.limits.steps = 4;
    session.limits.step_times = {0, 1, 2, 3};
    session.limits.tf_names = {"vorticity"};
    session.render = std::move(render);
    return session;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(explore_server)

BOOST_AUTO_TEST_CASE(a_view_replaced_before_it_was_rendered_gets_503_and_the_rendered_one_its_png) {
    using namespace tvvr::test::server;
    std::mutex m;
    std::vector<std::pair<std::uint64_t, bool>> asked;  // ticket, answer
    auto session = in_process_session([&](std::uint64_t ticket, const tvvr::serve::view_params&, bool answer) {
        const std::lock_guard l(m);
        asked.emplace_back(ticket, answer);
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
    auto session = in_process_session([&](std::uint64_t, const tvvr::serve::view_params&, bool) { ++asked; });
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
    auto session = in_process_session([&](std::uint64_t, const tvvr::serve::view_params&, bool) { ++asked; });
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
}

BOOST_AUTO_TEST_SUITE_END()
