// The live view's pure parts: routes, tokens, listen addresses, the hand-off slot, the store.
#include <boost/test/unit_test.hpp>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "common/error.hpp"
#include "metrics/csv.hpp"
#include "output/frame.hpp"
#include "runtime/coalescing_slot.hpp"
#include "serve/finished_run.hpp"
#include "serve/frame_store.hpp"
#include "serve/rules.hpp"
#include "fixtures.hpp"
#include "support/temp_dir.hpp"

using namespace tvvr;
using namespace tvvr::serve;
using tvvr::test::row;

BOOST_AUTO_TEST_CASE(only_the_fixed_routes_and_frame_numbers_match) {
    BOOST_TEST((match_route("/").kind == route_kind::asset));
    BOOST_TEST((match_route("/app.js?token=x").kind == route_kind::asset));
    BOOST_TEST((match_route("/api/run").kind == route_kind::api_run));
    BOOST_TEST((match_route("/api/frames?from=3").kind == route_kind::api_frames));
    BOOST_TEST((match_route("/frames/latest.png").kind == route_kind::latest_png));
    BOOST_TEST((match_route("/ws?token=1").kind == route_kind::websocket));
    const route r = match_route("/frames/0042.png?t=1");
    BOOST_TEST((r.kind == route_kind::frame_png));
    BOOST_TEST(r.step == 42);
    for (const char* bad : {"/frames/../../etc/passwd", "/frames/%2e%2e/%2e%2e/etc/passwd", "/frames/..%2F..%2Fetc%2Fpasswd.png",
                            "/frames/-1.png", "/frames/+1.png", "/frames/1.png/", "/frames/.png", "/frames/1234567890.png",
                            "/frames/1.PNG", "/frames//1.png", "//", "/index.html", "/../etc/passwd", "/%2e%2e%2fetc%2fpasswd",
                            "/api/run/", "/api/frames/../run", "", "frames/1.png"})
        BOOST_TEST((match_route(bad).kind == route_kind::not_found), bad);
}

BOOST_AUTO_TEST_CASE(the_token_is_taken_from_the_query_or_a_bearer_header) {
    BOOST_TEST(query_param("/x?a=1&token=ab&b", "token").value() == "ab");
    BOOST_TEST(!query_param("/x?tokens=ab", "token"));
    BOOST_TEST(!query_param("/x", "token"));
    BOOST_TEST(token_ok("", "/", ""));
    BOOST_TEST(token_ok("s3cret", "/?token=s3cret", ""));
    BOOST_TEST(token_ok("s3cret", "/", "Bearer s3cret"));
    BOOST_TEST(!token_ok("s3cret", "/", ""));
    BOOST_TEST(!token_ok("s3cret", "/?token=s3cre", ""));
    BOOST_TEST(!token_ok("s3cret", "/?token=s3crett", "Bearer nope"));
    BOOST_TEST(!token_ok("s3cret", "/", "Basic s3cret"));
    const std::string a = new_token(), b = new_token();
    BOOST_TEST(a.size() == 32u);
    BOOST_TEST(a != b);
    BOOST_TEST(a.find_first_not_of("0123456789abcdef") == std::string::npos);
}

BOOST_AUTO_TEST_CASE(listen_addresses_are_numeric_with_a_port_and_loopback_is_known) {
    const auto a = parse_listen("127.0.0.1:0", "--serve");
    BOOST_TEST(a.address == "127.0.0.1");
    BOOST_TEST(a.port == 0);
    BOOST_TEST(a.loopback);
    const auto b = parse_listen("[::1]:8080", "--serve");
    BOOST_TEST(b.address == "::1");
    BOOST_TEST(b.port == 8080);
    BOOST_TEST(b.loopback);
    BOOST_TEST(!parse_listen("0.0.0.0:80", "--serve").loopback);
    BOOST_TEST(parse_listen(":9000", "--serve").loopback);
    for (const char* bad : {"127.0.0.1", "localhost:80", "127.0.0.1:65536", "127.0.0.1:-1", "127.0.0.1:8o", "1.2.3:0"}) {
        try {
            (void)parse_listen(bad, "--serve");
            BOOST_ERROR("accepted " << bad);
        } catch (const tvvr::error& e) {
            BOOST_TEST(std::string(e.what()).starts_with("--serve '" + std::string(bad) + "'"), e.what());
        }
    }
    BOOST_TEST(page_url("127.0.0.1", 81, "") == "http://127.0.0.1:81/");
    BOOST_TEST(page_url("::1", 81, "ab") == "http://[::1]:81/?token=ab");
}

BOOST_AUTO_TEST_CASE(the_slot_merges_into_the_value_not_yet_taken_and_asks_for_one_wake_up_per_take) {
    runtime::coalescing_slot<std::vector<int>> slot;
    auto append = [](std::vector<int>& w, std::vector<int>&& v) { w.insert(w.end(), v.begin(), v.end()); };
    BOOST_TEST(!slot.take());
    BOOST_TEST(slot.put({1}, append));
    BOOST_TEST(!slot.put({2}, append));
    BOOST_TEST(!slot.put({3}, append));
    BOOST_TEST((slot.take().value() == std::vector<int>{1, 2, 3}));
    BOOST_TEST(!slot.take());
    BOOST_TEST(slot.put({4}, append));
}

namespace {
png_bytes bytes_of(std::size_t n, char c) { return std::make_shared<const std::string>(n, c); }
}  // namespace

BOOST_AUTO_TEST_CASE(the_store_keeps_rows_in_the_order_frames_appeared_with_the_csv_columns) {
    run_info info;
    info.frames_total = 5;
    frame_store store(info, 1000);
    store.add_rows({row(3, 1, 1.0), row(0, 0, 0.5)});
    BOOST_TEST(store.frames_done() == 2);
    BOOST_TEST(store.latest_step() == 0);  // the last to appear, no PNG pushed yet
    const auto j = nlohmann::json::parse(store.frames_json(0));
    BOOST_TEST(j["columns"].size() == metrics::frame_csv_columns().size());
    BOOST_TEST(j["columns"][2].get<std::string>() == "read_start_s");
    BOOST_TEST(j["rows"].size() == 2u);
    BOOST_TEST(j["rows"][0][0].get<int>() == 3);
    BOOST_TEST(j["rows"][0][1].get<int>() == 1);
    BOOST_TEST(j["rows"][0][2].get<double>() == 1.0);
    BOOST_TEST(j["rows"][0][10].get<double>() == 1.875);  // appears = written
    BOOST_TEST(nlohmann::json::parse(store.frames_json(1))["rows"].size() == 1u);
    BOOST_TEST(nlohmann::json::parse(store.frames_json(7))["rows"].size() == 0u);
}

BOOST_AUTO_TEST_CASE(the_png_cache_stays_within_its_bytes_and_keeps_the_newest) {
    run_info info;
    frame_store store(info, 250);
    for (int s = 0; s < 5; ++s) {
        store.add_rows({row(s, 0, s)});
        store.put_png(s, bytes_of(100, static_cast<char>('a' + s)));
    }
    BOOST_TEST(store.latest_step() == 4);
    BOOST_TEST(store.png(4)->front() == 'e');
    BOOST_TEST(store.png(3)->front() == 'd');
    BOOST_TEST(!store.png(2));  // evicted, and no files to read it back from
    BOOST_TEST(!store.png(9));  // never done
    store.put_png(5, bytes_of(1000, 'x'));  // alone over the limit: still kept, as the newest
    BOOST_TEST(!store.png(5));              // ...but not served: step 5 has no row, so it is not done
    store.add_rows({row(5, 0, 5)});
    BOOST_TEST(store.png(5)->size() == 1000u);
}

BOOST_AUTO_TEST_CASE(a_finished_run_is_read_from_its_frames_and_metrics_csv) {
    test::temp_dir dir;
    tvvr::image img(4, 2);
    for (std::size_t i = 0; i < img.pixels(); ++i) img.rgba[4 * i + 1] = img.rgba[4 * i + 3] = 1.0f;  // opaque green
    output::write_png(dir / "frame_0000.png", img, {0, 0, 0});
    output::write_png(dir / "frame_0002.png", img, {0, 0, 0});
    output::write_exr(dir / "frame_0001.exr", img, {});
    std::ofstream(dir / "frame_12.png") << "not a frame name";
    std::ofstream(dir / "notes.txt") << "x";
    metrics::run_log log;
    log.frames = {row(0, 0, 0.0), row(1, 1, 0.05), row(2, 0, 1.0)};
    metrics::write_frames_csv(dir / "metrics.csv", log);

    frame_store store = load_finished_run(dir.path(), {}, 1 << 20);
    BOOST_TEST(store.finished());
    BOOST_TEST(store.frames_done() == 3);
    BOOST_TEST(store.info().groups == 2);
    BOOST_TEST(store.info().width == 4);  // from the first frame file
    BOOST_TEST(store.info().height == 2);
    BOOST_TEST(store.latest_step() == 2);
    BOOST_TEST(!store.done(12));
    const auto png = store.png(1);  // from the EXR, converted
    BOOST_REQUIRE(png);
    std::ofstream(dir / "back.png", std::ios::binary) << *png;
    const auto px = output::read_png(dir / "back.png");
    BOOST_TEST(px.width == 4);
    BOOST_TEST(px.rgb[0] == 0);
    BOOST_TEST(px.rgb[1] == 255);
    BOOST_TEST(store.png(0)->substr(1, 3) == "PNG");

    std::filesystem::remove(dir / "metrics.csv");
    BOOST_TEST(load_finished_run(dir.path(), {}, 1 << 20).frames_done() == 3);  // the files alone
    test::temp_dir empty;
    BOOST_CHECK_THROW(load_finished_run(empty.path(), {}, 1 << 20), tvvr::error);
    BOOST_CHECK_THROW(load_finished_run(empty / "missing", {}, 1 << 20), tvvr::error);
}
