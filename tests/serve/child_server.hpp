#pragma once
// A tvvr child that serves (render --serve, view, explore): the URL it prints on stderr, and the
// port in it. Shared by the tests that run the real binary.
#include <signal.h>
#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <regex>
#include <string>
#include <thread>

#include "support/files.hpp"

namespace tvvr::test {

// The URL of the line `tvvr: live view at URL` once the child has printed it ("" if it never
// does, or the child ended first).
inline std::string wait_for_url(const std::filesystem::path& err, pid_t pid) {
    for (int i = 0; i < 3000; ++i) {
        const std::string log = read_all(err);
        if (const auto p = log.find("tvvr: live view at "); p != std::string::npos) {
            const auto end = log.find('\n', p);
            if (end != std::string::npos) return log.substr(p + 19, end - p - 19);
        }
        if (::kill(pid, 0) != 0) return {};
        std::this_thread::sleep_for(std::chrono::milliseconds(10));  // polling a child's output
    }
    return {};
}

// The port of a `http://HOST:PORT/` URL; 0 when it has none.
inline std::uint16_t port_of(const std::string& url) {
    std::smatch m;
    const std::regex re(R"(^http://[^/]*:(\d+)/)");
    return std::regex_search(url, m, re) ? static_cast<std::uint16_t>(std::stoi(m[1])) : 0;
}

// The port of the child's live view once it prints it; 0 if it never does.
inline std::uint16_t wait_for_port(const std::filesystem::path& err, pid_t pid) { return port_of(wait_for_url(err, pid)); }

}  // namespace tvvr::test
