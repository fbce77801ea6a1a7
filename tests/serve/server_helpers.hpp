// Helpers of the in-process server tests (test_server.cpp, test_refusals.cpp): a run's info, the
// loopback settings, waiting for what the server makes true, and reading back what it served.
#pragma once

#include <chrono>
#include <fstream>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "client.hpp"
#include "fixtures.hpp"
#include "output/frame.hpp"
#include "serve/server.hpp"
#include "support/temp_dir.hpp"

namespace tvvr::test::server {

using tvvr::serve::run_info;
using tvvr::serve::settings;
// The clients and fixtures both files use, brought in with `using namespace tvvr::test::server`.
using tvvr::test::get;
using tvvr::test::get_as;
using tvvr::test::host_header;
using tvvr::test::raw_request;
using tvvr::test::row;
using tvvr::test::solid;
using tvvr::test::tcp_client;
using tvvr::test::ws_client;

// Waits for a condition that the server makes true (never for a time), with a generous bound.
template <class F>
inline bool eventually(F f) {
    for (int i = 0; i < 3000; ++i) {
        if (f()) return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return false;
}



struct warnings {
    std::mutex m;
    std::vector<std::string> lines;
    std::function<void(const std::string&)> sink() {
        return [this](const std::string& s) {
            std::lock_guard l(m);
            lines.push_back(s);
        };
    }
    std::size_t count() {
        std::lock_guard l(m);
        return lines.size();
    }
};

inline run_info two_groups(int total) {
    run_info info;
    info.settings = {{"P", "4"}, {"L", "2"}, {"series", "test"}};
    info.groups = 2;
    info.frames_total = total;
    info.width = 8;
    info.height = 6;
    return info;
}

inline settings loopback(int max_connections = 32, std::chrono::milliseconds idle = std::chrono::milliseconds(10000)) {
    settings s;
    s.address = "127.0.0.1";
    s.port = 0;
    s.max_connections = max_connections;
    s.idle_timeout = idle;
    s.frame_interval = std::chrono::milliseconds(0);  // every frame goes out (pacing has its own test)
    return s;
}

inline int rows_served(std::uint16_t port, const std::string& q = "") {
    const auto r = get(port, "/api/frames" + q);
    if (r.status != 200) return -1;
    return static_cast<int>(nlohmann::json::parse(r.body)["rows"].size());
}

inline std::vector<unsigned char> pixels_of_png(const std::string& png) {
    tvvr::test::temp_dir d;
    std::ofstream(d / "f.png", std::ios::binary) << png;
    return output::read_png(d / "f.png").rgb;
}

}  // namespace tvvr::test::server
