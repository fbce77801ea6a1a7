// tvvr-bench runtime: message throughput and round-trip latency between two nodes, mailbox
// against a plain mutex-and-condition-variable queue between two threads, in the same run.
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <memory>
#include <mutex>
#include <thread>

#include "bench_common.hpp"
#include "runtime/machine.hpp"
#include "runtime/mailbox.hpp"

namespace tvvr::bench {
namespace {

struct msg {
    int step = 0;
    std::vector<int> payload;  // empty: measures the queue, not memcpy
};

// The baseline: what one would write without coroutines; threads block on the condvar.
class condvar_queue {
public:
    explicit condvar_queue(std::size_t cap) : cap_(cap) {}
    void push(msg m) {
        std::unique_lock lock(mu_);
        not_full_.wait(lock, [&] { return q_.size() < cap_; });
        q_.push_back(std::move(m));
        not_empty_.notify_one();
    }
    msg pop() {
        std::unique_lock lock(mu_);
        not_empty_.wait(lock, [&] { return !q_.empty(); });
        msg m = std::move(q_.front());
        q_.pop_front();
        not_full_.notify_one();
        return m;
    }

private:
    std::size_t cap_;
    std::mutex mu_;
    std::condition_variable not_full_, not_empty_;
    std::deque<msg> q_;
};

double mailbox_throughput(int n, std::size_t cap, runtime::pin_mode pin) {
    runtime::machine m({.nodes = 2, .pin = pin});
    runtime::mailbox<msg> box(cap);
    double t0 = 0, t1 = 0;
    m.run([]() -> asio::awaitable<void> { co_return; },
          [&](int node) -> asio::awaitable<void> {
              if (node == 0) {
                  t0 = now_s();
                  for (int i = 0; i < n; ++i) co_await box.send(msg{i, {}});
              } else {
                  for (int i = 0; i < n; ++i) (void)co_await box.receive();
                  t1 = now_s();
              }
          });
    return n / (t1 - t0);
}

double mailbox_roundtrip_us(int n, runtime::pin_mode pin) {
    runtime::machine m({.nodes = 2, .pin = pin});
    runtime::mailbox<msg> ping(1), pong(1);
    double t0 = 0, t1 = 0;
    m.run([]() -> asio::awaitable<void> { co_return; },
          [&](int node) -> asio::awaitable<void> {
              if (node == 0) {
                  t0 = now_s();
                  for (int i = 0; i < n; ++i) {
                      co_await ping.send(msg{i, {}});
                      (void)co_await pong.receive();
                  }
                  t1 = now_s();
              } else {
                  for (int i = 0; i < n; ++i) {
                      msg x = co_await ping.receive();
                      co_await pong.send(std::move(x));
                  }
              }
          });
    return (t1 - t0) / n * 1e6;
}

double condvar_throughput(int n, std::size_t cap) {
    condvar_queue q(cap);
    double t0 = now_s();
    std::thread consumer([&] {
        for (int i = 0; i < n; ++i) (void)q.pop();
    });
    for (int i = 0; i < n; ++i) q.push(msg{i, {}});
    consumer.join();
    return n / (now_s() - t0);
}

double condvar_roundtrip_us(int n) {
    condvar_queue ping(1), pong(1);
    std::thread echo([&] {
        for (int i = 0; i < n; ++i) pong.push(ping.pop());
    });
    double t0 = now_s();
    for (int i = 0; i < n; ++i) {
        ping.push(msg{i, {}});
        (void)pong.pop();
    }
    double t = now_s() - t0;
    echo.join();
    return t / n * 1e6;
}

}  // namespace

void add_runtime_bench(CLI::App& app, int& status) {
    struct options {
        std::string csv = "runtime.csv";
        int messages = 200000;
        int roundtrips = 20000;
        int repeat = 5;
        std::size_t capacity = 64;
    };
    auto opt = std::make_shared<options>();
    auto* sub = app.add_subcommand("runtime", "mailbox throughput and round-trip latency against a mutex+condvar queue");
    sub->add_option("--csv", opt->csv, "CSV file to append rows to")->capture_default_str();
    sub->add_option("--messages", opt->messages, "messages per throughput run")->capture_default_str();
    sub->add_option("--roundtrips", opt->roundtrips, "round trips per latency run")->capture_default_str();
    sub->add_option("--repeat", opt->repeat, "repeats; the median is reported")->capture_default_str();
    sub->add_option("--capacity", opt->capacity, "mailbox capacity for throughput")->capture_default_str();
    sub->callback([opt, &status] {
        csv_writer out(opt->csv, "benchmark,impl,pin,capacity,count,repeats,median,min,max,unit");
        auto report = [&](const char* bench, const char* impl, const char* pin, std::size_t cap, int count,
                          std::vector<double> xs, const char* unit) {
            const stats s = summarize(std::move(xs));
            char line[256];
            std::snprintf(line, sizeof line, "%s,%s,%s,%zu,%d,%d,%.6g,%.6g,%.6g,%s", bench, impl, pin, cap, count, s.n,
                          s.median, s.min, s.max, unit);
            out.row(line);
            std::printf("%-10s %-14s pin=%-4s median %.4g %s (min %.4g, max %.4g)\n", bench, impl, pin, s.median, unit,
                        s.min, s.max);
            return s.median;
        };
        for (auto [pin, name] : {std::pair{runtime::pin_mode::automatic, "auto"}, {runtime::pin_mode::off, "off"}}) {
            std::vector<double> mt, mr, ct, cr;
            // Interleave the variants so drift in the machine's load hits them alike.
            for (int r = 0; r < opt->repeat; ++r) {
                mt.push_back(mailbox_throughput(opt->messages, opt->capacity, pin));
                ct.push_back(condvar_throughput(opt->messages, opt->capacity));
                mr.push_back(mailbox_roundtrip_us(opt->roundtrips, pin));
                cr.push_back(condvar_roundtrip_us(opt->roundtrips));
            }
            const double a = report("throughput", "mailbox", name, opt->capacity, opt->messages, mt, "msg/s");
            const double b = report("throughput", "mutex_condvar", name, opt->capacity, opt->messages, ct, "msg/s");
            const double c = report("roundtrip", "mailbox", name, 1, opt->roundtrips, mr, "us");
            const double d = report("roundtrip", "mutex_condvar", name, 1, opt->roundtrips, cr, "us");
            std::printf("  mailbox/condvar: throughput x%.2f, round trip x%.2f\n", a / b, c / d);
        }
        status = 0;
    });
}

}  // namespace tvvr::bench
