// Test-side clients of the live view over plain sockets: raw HTTP requests (so tests can send
// what no library would: oversized lines, POST, traversal attempts) and a minimal WebSocket
// client (handshake, unmasked server frames, masked client text frames) for the pushes and for
// Chromium's DevTools protocol. Every read has a deadline, so a broken server fails a test
// instead of hanging it.
#pragma once

#include <poll.h>
#include <sys/socket.h>
#include <sys/time.h>

#include <asio/connect.hpp>
#include <asio/ip/tcp.hpp>
#include <asio/read.hpp>
#include <asio/read_until.hpp>
#include <asio/streambuf.hpp>
#include <asio/write.hpp>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

namespace tvvr::test {

struct http_response {
    int status = 0;      // 0: the server closed without an answer
    std::string head;    // status line and headers
    std::string body;
    std::string header(const std::string& name) const {
        const auto p = head.find("\r\n" + name + ": ");
        if (p == std::string::npos) return {};
        const auto b = p + 4 + name.size();
        return head.substr(b, head.find("\r\n", b) - b);
    }
};

class tcp_client {
public:
    explicit tcp_client(std::uint16_t port, int timeout_s = 20) : sock_(ctx_), timeout_ms_(timeout_s * 1000) {
        sock_.connect({asio::ip::make_address("127.0.0.1"), port});
        timeval tv{timeout_s, 0};
        ::setsockopt(sock_.native_handle(), SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
        ::setsockopt(sock_.native_handle(), SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
    }
    // Whether something can be read (data, the end, an error) within the deadline. The reads
    // below wait here first: asio's blocking read retries a timed-out recv (EAGAIN from
    // SO_RCVTIMEO) with a poll that has no timeout, so the socket option alone bounds nothing.
    bool readable() {
        pollfd p{sock_.native_handle(), POLLIN, 0};
        return ::poll(&p, 1, timeout_ms_) == 1;
    }
    // Whether something can be read within `ms` (for a test that nothing more comes).
    bool readable_within(int ms) {
        pollfd p{sock_.native_handle(), POLLIN, 0};
        return ::poll(&p, 1, ms) == 1;
    }
    // Sends what the server takes; a server that closes early (it refused the request) is
    // not an error here: the test looks at the answer.
    void send(const std::string& bytes) {
        asio::error_code ec;
        asio::write(sock_, asio::buffer(bytes), ec);
    }
    // Everything until the server closes (or the deadline passes).
    std::string read_all() {
        std::string out;
        char buf[65536];
        for (;;) {
            if (!readable()) break;
            asio::error_code ec;
            const std::size_t n = sock_.read_some(asio::buffer(buf), ec);
            out.append(buf, n);
            if (ec) break;
        }
        return out;
    }
    // Exactly n bytes, or throws.
    std::string read_exactly(std::size_t n) {
        std::string out(n, '\0');
        for (std::size_t got = 0; got < n;) {
            if (!readable()) throw std::runtime_error("no answer from the server within the deadline");
            got += sock_.read_some(asio::buffer(out.data() + got, n - got));  // throws at the end or on an error
        }
        return out;
    }
    // The bytes up to and including "\r\n\r\n".
    std::string read_head() {
        std::string out;
        while (out.size() < 65536 && !out.ends_with("\r\n\r\n")) out += read_exactly(1);
        return out;
    }
    asio::ip::tcp::socket& socket() { return sock_; }

private:
    asio::io_context ctx_;
    asio::ip::tcp::socket sock_;
    int timeout_ms_;
};

inline http_response parse_response(const std::string& raw) {
    http_response r;
    const auto end = raw.find("\r\n\r\n");
    if (raw.size() < 12 || end == std::string::npos) return r;
    r.status = std::stoi(raw.substr(9, 3));
    r.head = raw.substr(0, end + 2);
    r.body = raw.substr(end + 4);
    return r;
}

// One request as sent; the answer read until the server closes.
inline http_response raw_request(std::uint16_t port, const std::string& request) {
    tcp_client c(port);
    c.send(request);
    return parse_response(c.read_all());
}

// The Host header a browser sends for a page of http://127.0.0.1:PORT/ (the server refuses any
// other host, and any other port).
inline std::string host_header(std::uint16_t port) { return "Host: 127.0.0.1:" + std::to_string(port) + "\r\n"; }

inline http_response get(std::uint16_t port, const std::string& target, const std::string& extra_headers = {}) {
    return raw_request(port, "GET " + target + " HTTP/1.1\r\n" + host_header(port) + extra_headers + "Connection: close\r\n\r\n");
}
// The same with the request's own Host line (or none) and headers.
inline http_response get_as(std::uint16_t port, const std::string& target, const std::string& headers) {
    return raw_request(port, "GET " + target + " HTTP/1.1\r\n" + headers + "Connection: close\r\n\r\n");
}

// Standard base64 (RFC 4648) to bytes; what DevTools sends screenshots in.
inline std::string base64_decode(const std::string& in) {
    auto value = [](char c) -> int {
        if (c >= 'A' && c <= 'Z') return c - 'A';
        if (c >= 'a' && c <= 'z') return c - 'a' + 26;
        if (c >= '0' && c <= '9') return c - '0' + 52;
        return c == '+' ? 62 : c == '/' ? 63 : -1;
    };
    std::string out;
    unsigned bits = 0;
    int n = 0;
    for (char c : in) {
        const int v = value(c);
        if (v < 0) continue;  // '=' and line breaks
        bits = (bits << 6) | static_cast<unsigned>(v);
        n += 6;
        if (n >= 8) {
            n -= 8;
            out += static_cast<char>((bits >> n) & 0xff);
        }
    }
    return out;
}

// A WebSocket over a tcp_client: handshake, then whole messages (server frames are unmasked;
// client frames are masked, with a zero key, as RFC 6455 requires of clients).
class ws_client {
public:
    // `headers`: extra header lines (an Origin, another Host: then Host is not added).
    ws_client(std::uint16_t port, const std::string& target, const std::string& headers = {}) : c_(port) {
        const std::string host = headers.find("Host: ") == std::string::npos ? "Host: 127.0.0.1:" + std::to_string(port) + "\r\n" : "";
        c_.send("GET " + target + " HTTP/1.1\r\n" + host + headers +
                "Upgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
                "Sec-WebSocket-Version: 13\r\n\r\n");
        handshake_ = parse_response(c_.read_head());
    }
    int status() const { return handshake_.status; }

    struct message {
        int opcode = 0;  // 1 text, 2 binary, 8 close (payload: 2-byte code, reason)
        std::string payload;
        int close_code() const {
            return payload.size() >= 2 ? (static_cast<unsigned char>(payload[0]) << 8) | static_cast<unsigned char>(payload[1]) : 0;
        }
    };
    // The next data or close message (pings are answered; continuation frames joined).
    message next() {
        message m;
        for (;;) {
            const std::string h = c_.read_exactly(2);
            const int op = static_cast<unsigned char>(h[0]) & 0x0f;
            const bool fin = (static_cast<unsigned char>(h[0]) & 0x80) != 0;
            std::uint64_t len = static_cast<unsigned char>(h[1]) & 0x7f;
            if (len == 126 || len == 127) {
                const std::string ext = c_.read_exactly(len == 126 ? 2 : 8);
                len = 0;
                for (char b : ext) len = (len << 8) | static_cast<unsigned char>(b);
            }
            std::string payload = c_.read_exactly(len);
            if (op == 9) {  // ping: answer with a pong carrying the same payload
                send_frame(10, payload);
                continue;
            }
            if (op == 10) continue;
            if (op != 0) m.opcode = op;
            m.payload += payload;
            if (fin) return m;
        }
    }
    void send_text(const std::string& text) { send_frame(1, text); }
    tcp_client& tcp() { return c_; }

private:
    void send_frame(int opcode, const std::string& payload) {
        std::string f;
        f += static_cast<char>(0x80 | opcode);
        if (payload.size() < 126) {
            f += static_cast<char>(0x80 | payload.size());
        } else if (payload.size() < 65536) {
            f += static_cast<char>(0x80 | 126);
            f += static_cast<char>(payload.size() >> 8);
            f += static_cast<char>(payload.size() & 0xff);
        } else {
            f += static_cast<char>(0x80 | 127);
            for (int i = 7; i >= 0; --i) f += static_cast<char>((static_cast<std::uint64_t>(payload.size()) >> (8 * i)) & 0xff);
        }
        f += std::string(4, '\0');  // the masking key: zero leaves the payload as it is
        c_.send(f + payload);
    }
    tcp_client c_;
    http_response handshake_;
};

}  // namespace tvvr::test
