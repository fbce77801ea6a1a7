// The live view as the user starts it: the real build/tvvr (TVVR_BUILD_DIR) as a child process,
// `tvvr view` and `tvvr render --serve`, reached over loopback with the test's own clients.
#include <boost/test/unit_test.hpp>

#include <sys/socket.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <regex>
#include <thread>

#include "client.hpp"
#include "fixtures.hpp"
#include "common/image.hpp"
#include "output/frame.hpp"
#include "support/spawn.hpp"
#include "support/temp_dir.hpp"

using tvvr::test::get;
using tvvr::test::solid;
using tvvr::test::ws_client;
using tvvr::testing::run_tvvr;

namespace {

std::string slurp(const std::filesystem::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

// The URL of the line `tvvr: live view at URL` once the child has printed it ("" if it never does).
std::string wait_for_url(const std::filesystem::path& err, pid_t pid) {
    for (int i = 0; i < 3000; ++i) {
        const std::string log = slurp(err);
        if (const auto p = log.find("tvvr: live view at "); p != std::string::npos) {
            const auto end = log.find('\n', p);
            if (end != std::string::npos) return log.substr(p + 19, end - p - 19);
        }
        if (::kill(pid, 0) != 0) return {};
        std::this_thread::sleep_for(std::chrono::milliseconds(10));  // polling a child's output
    }
    return {};
}

std::uint16_t port_of(const std::string& url) {
    std::smatch m;
    const std::regex re(R"(^http://[^/]*:(\d+)/)");
    return std::regex_search(url, m, re) ? static_cast<std::uint16_t>(std::stoi(m[1])) : 0;
}


}  // namespace

BOOST_AUTO_TEST_CASE(a_non_loopback_bind_gets_a_token_of_its_own_and_every_request_needs_it) {
    tvvr::test::temp_dir tmp;
    std::filesystem::create_directories(tmp / "run");
    tvvr::output::write_png(tmp / "run" / tvvr::output::frame_name(0, tvvr::output::format::png), solid(4, 3, 0, 1, 0), {0, 0, 0});
    std::string url, token;
    int unauthorised = 0, with_query = 0, with_bearer = 0, ws_without = 0, ws_with = 0;
    const auto r = run_tvvr({"view", (tmp / "run").string(), "--serve", "0.0.0.0:0"}, tmp / "err.txt", {}, [&](pid_t pid) {
        url = wait_for_url(tmp / "err.txt", pid);
        const std::uint16_t port = port_of(url);
        if (port != 0) {
            if (const auto p = url.find("?token="); p != std::string::npos) token = url.substr(p + 7);
            unauthorised = get(port, "/frames/latest.png").status;
            with_query = get(port, "/api/run?token=" + token).status;
            with_bearer = get(port, "/frames/latest.png", "Authorization: Bearer " + token + "\r\n").status;
            ws_without = ws_client(port, "/ws").status();
            ws_with = ws_client(port, "/ws?token=" + token).status();
        }
        ::kill(pid, SIGTERM);
    });
    BOOST_TEST(url.starts_with("http://0.0.0.0:"), url);
    BOOST_TEST(std::regex_match(token, std::regex("[0-9a-f]{32}")), token);
    BOOST_TEST(unauthorised == 401);
    BOOST_TEST(with_query == 200);
    BOOST_TEST(with_bearer == 200);
    BOOST_TEST(ws_without == 401);
    BOOST_TEST(ws_with == 101);
    BOOST_TEST(r.status == 0, r.err);
    BOOST_TEST(r.err == "tvvr: live view at " + url + "\n");  // nothing else: no warning
}

BOOST_AUTO_TEST_CASE(loopback_needs_no_token_unless_one_is_given) {
    tvvr::test::temp_dir tmp;
    std::filesystem::create_directories(tmp / "run");
    tvvr::output::write_png(tmp / "run" / tvvr::output::frame_name(0, tvvr::output::format::png), solid(4, 3, 0, 1, 0), {0, 0, 0});
    for (const bool given : {false, true}) {
        std::vector<std::string> args{"view", (tmp / "run").string(), "--serve", "127.0.0.1:0"};
        if (given) args.insert(args.end(), {"--serve-token", "s3cret"});
        std::string url;
        int plain = 0, with = 0;
        const auto err = tmp / (given ? "err_token.txt" : "err.txt");  // not the other run's
        const auto r = run_tvvr(args, err, {}, [&](pid_t pid) {
            url = wait_for_url(err, pid);
            if (const std::uint16_t port = port_of(url)) {
                plain = get(port, "/").status;
                with = get(port, "/?token=s3cret").status;
            }
            ::kill(pid, SIGINT);
        });
        BOOST_TEST(url.ends_with(given ? "/?token=s3cret" : "/"), url);
        BOOST_TEST(plain == (given ? 401 : 200));
        BOOST_TEST(with == 200);
        BOOST_TEST(r.status == 0, r.err);
    }
}

// A whole `tvvr render --serve` with a client that reads everything and one that never reads
// (a 4 kB receive buffer), the reads slowed to about 3 s (16 steps of 256 kB at 1 MB/s, less the
// I/O manager's first free MiB) so both connect while it goes on: the run ends as it would without them (exit 0, every frame written),
// the reading client gets every row, `finished`, and the close code 1001 (going away).
BOOST_AUTO_TEST_CASE(a_run_with_a_reading_and_a_stalled_client_ends_normally_and_closes_both) {
    tvvr::test::temp_dir tmp;
    const auto synth = run_tvvr({"synth", "-o", (tmp / "series").string(), "--steps", "16", "--size", "40"}, tmp / "synth.txt");
    BOOST_REQUIRE(synth.status == 0);
    std::size_t rows = 0;
    bool finished = false;
    int close_code = 0, status = 0;
    std::string url;
    const auto r = run_tvvr(
        {"render", (tmp / "series").string(), "-o", (tmp / "out").string(), "-P", "2", "-L", "2", "--format", "png", "-q",
         "--io-bandwidth", "1", "--serve", "127.0.0.1:0"},
        tmp / "err.txt", {}, [&](pid_t pid) {
            url = wait_for_url(tmp / "err.txt", pid);
            const std::uint16_t port = port_of(url);
            if (port == 0) return;
            ws_client stalled(port, "/ws");
            int rcv = 4096;
            ::setsockopt(stalled.tcp().socket().native_handle(), SOL_SOCKET, SO_RCVBUF, &rcv, sizeof rcv);
            ws_client reader(port, "/ws");
            status = reader.status();
            try {
                for (;;) {
                    const auto m = reader.next();
                    if (m.opcode == 8) {
                        close_code = m.close_code();
                        break;
                    }
                    if (m.opcode != 1) continue;
                    const auto j = nlohmann::json::parse(m.payload);
                    if (j["type"] == "rows") rows = j["from"].get<std::size_t>() + j["rows"].size();
                    if (j["type"] == "finished") finished = true;
                }
            } catch (const std::exception&) {
            }
        });
    BOOST_TEST(status == 101);
    BOOST_TEST(r.status == 0, r.err);
    BOOST_TEST(r.err == "tvvr: live view at " + url + "\n");
    BOOST_TEST(rows == 16u);
    BOOST_TEST(finished);
    BOOST_TEST(close_code == 1001);
    for (int s = 0; s < 16; ++s)
        BOOST_TEST(std::filesystem::exists(tmp / "out" / tvvr::output::frame_name(s, tvvr::output::format::png)), s);
}

BOOST_AUTO_TEST_CASE(bad_serve_options_fail_before_anything_listens_naming_the_option) {
    tvvr::test::temp_dir tmp;
    std::filesystem::create_directories(tmp / "run");
    tvvr::output::write_png(tmp / "run" / tvvr::output::frame_name(0, tvvr::output::format::png), solid(4, 3, 0, 1, 0), {0, 0, 0});
    for (const auto& [args, names] : std::vector<std::pair<std::vector<std::string>, std::string>>{
             {{"--serve", "localhost:8080"}, "--serve"},
             {{"--serve", "127.0.0.1"}, "--serve"},
             {{"--serve", "127.0.0.1:70000"}, "--serve"},
             {{"--serve", "127.0.0.1:0", "--serve-max-connections", "0"}, "--serve-max-connections"},
             {{"--serve", "127.0.0.1:0", "--serve-token", "a&b"}, "--serve-token"}}) {
        std::vector<std::string> full{"view", (tmp / "run").string()};
        full.insert(full.end(), args.begin(), args.end());
        const auto r = run_tvvr(full, tmp / "err.txt");
        BOOST_TEST(r.status != 0, args[1]);
        BOOST_TEST(r.err.find(names) != std::string::npos, r.err);
        BOOST_TEST(r.err.find("live view at") == std::string::npos, r.err);
    }
}
