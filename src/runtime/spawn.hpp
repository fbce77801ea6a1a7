// Coroutine helpers: start a stage on a node, and await a result that another node produces.
#pragma once

#include <asio/co_spawn.hpp>
#include <asio/io_context.hpp>
#include <asio/use_awaitable.hpp>
#include <exception>
#include <utility>

namespace tvvr::runtime {

// Runs `stage` on `node`'s loop and suspends the caller until it finishes; the caller resumes on
// its own node with the stage's result, or with its exception rethrown. Callable from any
// node's coroutine. The stage owns whatever it captured; nothing is shared with the caller.
template <class T>
asio::awaitable<T> run_on(asio::io_context& node, asio::awaitable<T> stage) {
    co_return co_await asio::co_spawn(node, std::move(stage), asio::use_awaitable);
}

}  // namespace tvvr::runtime
