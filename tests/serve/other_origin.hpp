// A page of a second origin for the browser tests (browser_check.cpp, cross_origin_check.cpp):
// served by the test itself on another loopback port, so that headless Chromium visits the live
// view's server from an origin that is not the page's own.
#pragma once

#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>

namespace tvvr::test {

// A second origin: an HTTP server of the test on another loopback port whose one page (for any
// request) is `page`: what a page of another site, open in the user's browser, could do to a
// live view on loopback (cross_site_page below). Its serving thread answers until destruction.
class other_origin {
public:
    explicit other_origin(std::string page) {
        fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
        sockaddr_in a{};
        a.sin_family = AF_INET;
        a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        socklen_t len = sizeof a;
        if (fd_ < 0 || ::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 || ::listen(fd_, 8) != 0 ||
            ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len) != 0)
            throw std::runtime_error("cannot listen for the second origin");
        port_ = ntohs(a.sin_port);
        page_ = std::move(page);
        thread_ = std::thread([this] { serve(); });
    }
    ~other_origin() {
        stop_ = true;
        thread_.join();
        ::close(fd_);
    }
    std::uint16_t port() const { return port_; }

private:
    void serve() {
        while (!stop_) {
            pollfd p{fd_, POLLIN, 0};
            if (::poll(&p, 1, 100) != 1) continue;
            const int c = ::accept4(fd_, nullptr, nullptr, SOCK_CLOEXEC);
            if (c < 0) continue;
            std::string req;
            char buf[4096];
            while (req.find("\r\n\r\n") == std::string::npos && req.size() < 65536) {
                pollfd q{c, POLLIN, 0};
                if (::poll(&q, 1, 2000) != 1) break;
                const ssize_t n = ::recv(c, buf, sizeof buf, 0);
                if (n <= 0) break;
                req.append(buf, static_cast<std::size_t>(n));
            }
            const std::string answer = "HTTP/1.1 200 OK\r\nContent-Type: text/html; charset=utf-8\r\nContent-Length: " +
                                       std::to_string(page_.size()) + "\r\nConnection: close\r\n\r\n" + page_;
            (void)::send(c, answer.data(), answer.size(), MSG_NOSIGNAL);
            ::close(c);
        }
    }
    int fd_ = -1;
    std::uint16_t port_ = 0;
    std::string page_;
    std::atomic<bool> stop_{false};  // set by the destructor, read by the serving thread; seq_cst: one flag, no data
    std::thread thread_;
};

// The page a site could serve to hijack a live view on loopback at `live` ("127.0.0.1:PORT"):
// it opens the WebSocket (and sends a view change when it opens), reads `api` with fetch, and
// `extra` (more script) may try more. What happened is left in window.result: opened, messages,
// closed, code, api ('refused' or 'read ...').
inline std::string cross_site_page(const std::string& live, const std::string& api, const std::string& extra = {}) {
    return R"(<!doctype html><meta charset="utf-8"><title>another origin</title><script>
window.result = {opened: false, messages: 0, closed: false, code: 0, api: 'pending'};
const ws = new WebSocket('ws://)" + live + R"(/ws');
ws.onopen = () => { window.result.opened = true; ws.send(JSON.stringify({type: 'view', azimuth: 10})); };
ws.onmessage = () => { window.result.messages++; };
ws.onclose = (e) => { window.result.closed = true; window.result.code = e.code; };
fetch('http://)" + live + api + R"(').then(r => r.text()).then(t => { window.result.api = 'read ' + t.slice(0, 60); },
                                                      () => { window.result.api = 'refused'; });
)" + extra + R"(</script>)";
}

}  // namespace tvvr::test
