// Test helpers of the io suite: files of known bytes and running one coroutine to completion.
#pragma once

#include <cstddef>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <fstream>
#include <vector>

#include <asio/co_spawn.hpp>
#include <asio/io_context.hpp>

namespace tvvr::test {

// Byte i of the pattern file: a function of i that is not periodic in 4096 or a chunk size.
inline std::byte pattern_byte(std::uint64_t i) {
    return static_cast<std::byte>((i * 2654435761u >> 13) ^ (i >> 8));
}

inline void write_pattern(const std::filesystem::path& p, std::uint64_t n) {
    std::vector<std::byte> b(n);
    for (std::uint64_t i = 0; i < n; ++i) b[i] = pattern_byte(i);
    std::ofstream f(p, std::ios::binary);
    f.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(n));
}

// Runs `make()`'s coroutine on `ctx` until it finishes; rethrows what it threw.
template <class Make>
void run_coroutine(asio::io_context& ctx, Make make) {
    std::exception_ptr failure;
    bool done = false;
    asio::co_spawn(ctx, make(), [&](std::exception_ptr e) {
        failure = e;
        done = true;
    });
    ctx.restart();
    while (!done && ctx.run_one() > 0) {
    }
    if (failure) std::rethrow_exception(failure);
}

}  // namespace tvvr::test
