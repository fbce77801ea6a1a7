// The live view's pure parts: routes, tokens, listen addresses, the hand-off slot, the store.
#include <boost/test/unit_test.hpp>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include <sys/stat.h>
#include <unistd.h>

#include "common/error.hpp"
#include "common/one_line.hpp"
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

namespace {
std::string read_text(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}
}  // namespace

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

BOOST_AUTO_TEST_CASE(a_host_header_names_this_server_only_by_its_names_or_address_with_its_port) {
    // Bound to loopback.
    for (const char* ok : {"127.0.0.1:8080", "localhost:8080", "LOCALHOST:8080", "[::1]:8080", "[0:0:0:0:0:0:0:1]:8080"})
        BOOST_TEST(host_ok(ok, "127.0.0.1", 8080), ok);
    for (const char* bad : {"evil.example:8080", "evil.example", "127.0.0.1", "127.0.0.1:8081", "localhost", "localhost.:8080",
                            "127.1:8080", "0x7f.0.0.1:8080", "10.1.2.3:8080", "localhost:8080:8080", "[::1:8080", "[::1]8080",
                            "user@localhost:8080", "localhost:", "localhost:+8080", "localhost:008080", ":8080", "", "local host:8080",
                            "localhost%2e:8080", "[evil]:8080"})
        BOOST_TEST(!host_ok(bad, "127.0.0.1", 8080), bad);
    // Port 80 may be left out, as browsers do.
    BOOST_TEST(host_ok("localhost", "127.0.0.1", 80));
    BOOST_TEST(host_ok("127.0.0.1:80", "127.0.0.1", 80));
    // Bound to one other address: that address too, and no other.
    BOOST_TEST(host_ok("192.168.1.5:8080", "192.168.1.5", 8080));
    BOOST_TEST(!host_ok("192.168.1.6:8080", "192.168.1.5", 8080));
    BOOST_TEST(host_ok("[fe80::1]:8080", "fe80::1", 8080));
    BOOST_TEST(host_ok("localhost:8080", "192.168.1.5", 8080));  // through ssh -L 8080:127.0.0.1:8080
    // Bound to every address: any address (a page loaded from that address), never a name.
    BOOST_TEST(host_ok("192.168.1.6:8080", "0.0.0.0", 8080));
    BOOST_TEST(host_ok("[2001:db8::1]:8080", "::", 8080));
    BOOST_TEST(!host_ok("evil.example:8080", "0.0.0.0", 8080));
    BOOST_TEST(!host_ok("192.168.1.6:8081", "0.0.0.0", 8080));
    const auto a = parse_authority("[0:0::1]:81");
    BOOST_REQUIRE(a);
    BOOST_TEST(a->host == "::1");
    BOOST_TEST(a->port == 81);
    BOOST_TEST(a->numeric);
    BOOST_TEST(parse_authority("LocalHost")->host == "localhost");
    BOOST_TEST(parse_authority("LocalHost")->port == 80);
    BOOST_TEST(!parse_authority("localhost:65536"));
}

BOOST_AUTO_TEST_CASE(an_origin_lets_a_request_in_only_when_it_is_the_pages_own_or_there_is_none) {
    BOOST_TEST(origin_ok("", "127.0.0.1:8080"));  // no Origin: not a browser
    BOOST_TEST(origin_ok("http://127.0.0.1:8080", "127.0.0.1:8080"));
    BOOST_TEST(origin_ok("HTTP://LOCALHOST:8080", "localhost:8080"));
    BOOST_TEST(origin_ok("http://[::1]:8080", "[0::1]:8080"));
    BOOST_TEST(origin_ok("http://localhost", "localhost:80"));
    for (const char* bad : {"http://127.0.0.1:8081", "http://localhost:8080", "http://127.0.0.1", "https://127.0.0.1:8080", "null",
                            "ws://127.0.0.1:8080", "http://127.0.0.1:8080/", "http://127.0.0.1:8080.evil.example",
                            "http://evil.example:8080", "http://user@127.0.0.1:8080", "file://", "http:/127.0.0.1:8080",
                            "http://127.0.0.1:8080, http://127.0.0.1:8080"})
        BOOST_TEST(!origin_ok(bad, "127.0.0.1:8080"), bad);
}

BOOST_AUTO_TEST_CASE(a_token_is_1_to_256_characters_that_a_url_carries_as_they_are) {
    BOOST_TEST(token_problem("s3cret").empty());
    BOOST_TEST(token_problem("A-Za-z0-9._~").empty());
    BOOST_TEST(token_problem(new_token()).empty());
    BOOST_TEST(token_problem(std::string(256, 'a')).empty());
    BOOST_TEST(!token_problem(std::string(257, 'a')).empty());
    BOOST_TEST(!token_problem("").empty());
    for (const char* bad : {"\xc3\xa9", "a\x1b[2Jb", "a\tb", "a b", "a&b", "a?b", "a#b", "a%41", "a+b", "a/b", "a=b", "a\x7f", "a\nb"})
        BOOST_TEST(!token_problem(bad).empty(), one_line(bad));
    // The reason never repeats the token (it may hold terminal escapes).
    BOOST_TEST(token_problem("a\x1b[2Jb").find('\x1b') == std::string::npos);
}

// Frames are read only from regular files of the directory: a link (to a file or a directory),
// a FIFO (which must not block), a directory are refused by name; a file of the limit is read,
// one byte more is refused; a directory swapped for a link to another after the first read is
// not followed there.
BOOST_AUTO_TEST_CASE(a_frame_is_read_only_from_a_regular_file_of_its_directory_within_the_limit) {
    test::temp_dir tmp;
    const auto dir = tmp / "run";
    std::filesystem::create_directories(dir);
    std::ofstream(tmp / "secret.txt") << "root:x:0:0 secret";
    std::ofstream(dir / "a.png") << std::string(100, 'a');
    std::ofstream(dir / "b.png") << std::string(101, 'b');
    std::filesystem::create_symlink(tmp / "secret.txt", dir / "link.png");
    std::filesystem::create_symlink(tmp.path(), dir / "dirlink.png");
    std::filesystem::create_directories(dir / "sub.png");
    BOOST_REQUIRE(::mkfifo((dir / "fifo.png").c_str(), 0600) == 0);
    frame_dir frames(dir, 100);
    BOOST_TEST(frames.read("a.png").value() == std::string(100, 'a'));
    BOOST_TEST(frames.read_prefix("a.png", 8).value() == std::string(8, 'a'));
    BOOST_TEST(!frames.read("missing.png"));
    BOOST_TEST(!frames.read("../secret.txt"));  // a name, never a path
    auto refused = [&](const std::string& name, const std::string& why) {
        try {
            (void)frames.read(name);
            BOOST_ERROR(name << " was read");
        } catch (const tvvr::error& e) {
            BOOST_TEST(std::string(e.what()).starts_with((dir / name).string() + ": "), e.what());
            BOOST_TEST(std::string(e.what()).find(why) != std::string::npos, e.what());
        }
    };
    refused("b.png", "101 bytes, more than the 100 bytes");
    refused("link.png", "symbolic link");
    refused("dirlink.png", "symbolic link");
    refused("sub.png", "not a regular file");
    refused("fifo.png", "not a regular file");
    std::string via_path;
    BOOST_TEST(frames.with_path("a.png", [&](const std::filesystem::path& p) { via_path = read_text(p); }));
    BOOST_TEST(via_path == std::string(100, 'a'));
    BOOST_TEST(!frames.with_path("missing.png", [](const std::filesystem::path&) {}));
    BOOST_CHECK_THROW(frames.with_path("link.png", [](const std::filesystem::path&) {}), tvvr::error);
    // The directory is opened once: made a link to another directory later, it is still itself.
    std::filesystem::rename(dir, tmp / "run.old");
    std::filesystem::create_directories(tmp / "other");
    std::ofstream(tmp / "other" / "a.png") << "other";
    std::filesystem::create_symlink(tmp / "other", dir);
    BOOST_TEST(frames.read("a.png").value() == std::string(100, 'a'));
    // A directory that is not there (yet: a run's output) reads nothing until it is.
    frame_dir later(tmp / "not-yet", 100);
    BOOST_TEST(!later.read("a.png"));
    std::filesystem::create_directories(tmp / "not-yet");
    std::ofstream(tmp / "not-yet" / "a.png") << "now";
    BOOST_TEST(later.read("a.png").value() == "now");
}

// tvvr view's directory: links are not listed as frames; the metrics CSV, a control file, is
// refused before it is read when it is a FIFO (the read would block), a device (/dev/zero never
// ends), a directory, or larger than 256 MiB (a sparse file: nothing is written).
BOOST_AUTO_TEST_CASE(a_finished_run_lists_no_link_and_refuses_a_metrics_file_that_is_no_regular_file_or_too_large) {
    test::temp_dir tmp;
    const auto dir = tmp / "run";
    std::filesystem::create_directories(dir);
    tvvr::image img(4, 2);
    for (std::size_t i = 0; i < img.pixels(); ++i) img.rgba[4 * i + 3] = 1.0f;
    output::write_png(dir / "frame_0000.png", img, {0, 0, 0});
    output::write_png(tmp / "outside.png", img, {0, 0, 0});
    std::filesystem::create_symlink(tmp / "outside.png", dir / "frame_0001.png");
    std::filesystem::create_symlink(tmp / "outside.png", dir / "frame_0002.exr");
    frame_store store = load_finished_run(dir, {}, 1 << 20);
    BOOST_TEST(store.frames_done() == 1);
    BOOST_TEST(!store.done(1));
    BOOST_TEST(!store.done(2));
    BOOST_TEST(store.info().width == 4);  // from the PNG's header
    BOOST_TEST(store.info().height == 2);
    // DIR/metrics.csv as a link (to a real frames CSV outside) is not taken by default.
    metrics::run_log log;
    log.frames = {row(0, 0, 0.0)};
    metrics::write_frames_csv(tmp / "outside.csv", log);
    std::filesystem::create_symlink(tmp / "outside.csv", dir / "metrics.csv");
    const frame_store linked = load_finished_run(dir, {}, 1 << 20);
    BOOST_TEST(linked.info().settings.back().second == "none");
    BOOST_TEST(nlohmann::json::parse(linked.frames_json(0))["rows"][0].size() == 1u);  // [step]: no metrics
    BOOST_TEST(load_finished_run(dir, dir / "metrics.csv", 1 << 20).info().settings.back().second == (dir / "metrics.csv").string());

    BOOST_REQUIRE(::mkfifo((tmp / "fifo.csv").c_str(), 0600) == 0);
    {
        std::ofstream(tmp / "huge.csv");
    }
    BOOST_REQUIRE(::truncate((tmp / "huge.csv").c_str(), (std::int64_t{256} << 20) + 1) == 0);
    for (const auto& [file, why] : std::vector<std::pair<std::filesystem::path, std::string>>{
             {tmp / "fifo.csv", "is not a regular file"},
             {"/dev/zero", "is not a regular file"},
             {tmp.path(), "is a directory"},
             {tmp / "huge.csv", "larger than 256 MiB"},
             {tmp / "missing.csv", "cannot open a CSV file"}}) {
        try {
            (void)load_finished_run(dir, file, 1 << 20);
            BOOST_ERROR(file << " was read");
        } catch (const tvvr::error& e) {
            BOOST_TEST(std::string(e.what()).starts_with(file.string() + ": "), e.what());
            BOOST_TEST(std::string(e.what()).find(why) != std::string::npos, e.what());
        }
    }
    // A CSV's own errors name the file, not the descriptor it was read through.
    std::ofstream(tmp / "bad.csv") << "not,a,frames,csv\n1,2,3,4\n";
    try {
        (void)load_finished_run(dir, tmp / "bad.csv", 1 << 20);
        BOOST_ERROR("bad.csv was read");
    } catch (const tvvr::error& e) {
        BOOST_TEST(std::string(e.what()).starts_with((tmp / "bad.csv").string()), e.what());
    }
}
