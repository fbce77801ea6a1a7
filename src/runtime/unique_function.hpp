// A move-only type-erased callable: Asio 1.22 has no any_completion_handler, and the
// handlers of suspended coroutines are move-only, so std::function cannot hold them.
#pragma once

#include <memory>
#include <utility>

namespace tvvr::runtime {

template <class Signature>
class unique_function;

template <class R, class... Args>
class unique_function<R(Args...)> {
public:
    unique_function() = default;
    template <class F>
    unique_function(F f) : impl_(std::make_unique<model<F>>(std::move(f))) {}  // NOLINT: implicit by design

    R operator()(Args... args) { return impl_->call(std::forward<Args>(args)...); }
    explicit operator bool() const { return impl_ != nullptr; }

private:
    struct concept_ {
        virtual ~concept_() = default;
        virtual R call(Args... args) = 0;
    };
    template <class F>
    struct model final : concept_ {
        explicit model(F f) : f_(std::move(f)) {}
        R call(Args... args) override { return f_(std::forward<Args>(args)...); }
        F f_;
    };
    std::unique_ptr<concept_> impl_;
};

}  // namespace tvvr::runtime
