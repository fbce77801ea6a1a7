// Views on demand (tvvr explore): the host takes view requests from a queue instead of a fixed
// timeline, and the plan's nodes render each one (bricks, compositing, the same kernel).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "common/camera_params.hpp"
#include "common/image.hpp"
#include "common/value_range.hpp"
#include "pipeline/plan.hpp"
#include "runtime/coalescing_slot.hpp"

namespace asio {
class io_context;
}

namespace tvvr::pipeline {

// One view asked for: a series step and everything its frame is rendered with besides.
struct view_request {
    std::uint64_t ticket = 0;  // the asker's number, handed back with the image; increasing
    bool answer = false;       // an asker waits for this very view (an HTTP request): when a newer
                               // one replaces it before it is rendered, it is told (superseded)
    int step = 0;              // series step, 0 .. series size - 1 (checked by the asker)
    camera_params camera;      // azimuth, elevation, zoom, roll, width, height, ...
    std::string tf;            // a preset name, or the --tf the plan was made with
    std::optional<value_range> range;  // the transfer function's range; none: the plan's (of the step)
    double opacity_scale = 1.0;
};

// When a view passed the host's stages (steady clock; all default for a superseded one): taken
// from the queue, its bricks sent to the group (its step read and cut, or voxels_kept), and its
// frame assembled from the group's pieces (the nodes' init, ray cast and composite done).
struct view_times {
    std::chrono::steady_clock::time_point taken, sent, assembled;
};

// A view's frame (premultiplied RGBA, the plan's background not yet under it), or an empty image
// when a newer request replaced this one before it was rendered (then only for `answer` ones).
// `answer` is the request's. Called on the host's thread; must not block.
using view_result_fn = std::function<void(std::uint64_t ticket, bool answer, tvvr::image&&, const view_times&)>;
// A view whose step cannot be read or decoded: why (one line naming the file). Host thread.
using view_error_fn = std::function<void(std::uint64_t ticket, const std::string& why)>;

// Where the view requests wait for the host: latest-wins. A request put while another waits
// replaces it (a drag coalesces into its newest view, never a queue of stale ones); the replaced
// one's ticket is kept only when its asker waits for an answer, so what waits is bounded by the
// askers that wait (the server's connection limit), never by the rate of requests.
class view_queue {
public:
    // Any thread (the server's). Never waits for the host. Returns the ticket of a request with no
    // asker waiting (answer false) that this one replaced before the host took it: its frame
    // never comes and nothing else says so (0: none replaced).
    std::uint64_t submit(view_request r);
    // Any thread, once no more submit() calls can come: serve_views returns once its frames
    // in flight are done.
    void close();

    struct pending {
        view_request latest;
        std::vector<std::uint64_t> superseded;  // tickets replaced before they were taken (answer ones)
    };
    // Host thread (serve_views).
    std::optional<pending> take() { return slot_.take(); }
    bool closed() const { return closed_.load(std::memory_order_seq_cst); }
    // serve_views: the context to wake and how, set once before it waits for the first request,
    // and taken back before the context goes (waiting for a wake-up being posted to finish).
    void attach(asio::io_context* ctx, std::function<void()> wake);
    void detach();

private:
    void wake_host();
    runtime::coalescing_slot<pending> slot_;
    // seq_cst: attach() stores the context and then reads closed_; close() stores closed_ and
    // then reads the context, so one of the two sees the other and the host is always woken.
    std::atomic<asio::io_context*> ctx_{nullptr};
    std::atomic<bool> closed_{false};
    // wake_host() calls between their load of ctx_ and the end of their post; detach() waits for
    // none after clearing ctx_ (seq_cst: a caller that loaded the context counted itself first).
    std::atomic<int> posting_{0};
    std::function<void()> wake_;  // host-thread only; written before ctx_ is published
};

struct views_result {
    std::uint64_t views = 0;      // views rendered
    std::uint64_t superseded = 0; // requests replaced before they were rendered
    std::uint64_t steps_read = 0; // reads of a step (a step read again after it left the cache counts again)
    std::exception_ptr error;     // a failure during the run (runtime::run_error naming the node)
};

// Runs plan's P nodes in its L groups and renders every view `q` hands over until q.close(),
// then returns once the frames in flight are done. Each view goes to the group after the last
// one's, at most one frame in flight per group; a view of the same step and range as its
// group's previous one sends no voxels (the nodes render the bricks they kept). The steps
// visited stay in memory, the plan.io.pool_steps most recent (what make_plan's memory check
// counted), and while no request waits the next steps in the direction of the last two views'
// steps are read ahead (plan.io.readahead of them). Only plan.flow.dist == bricks. `on_view` gets each
// frame on the host's thread. A step that cannot be read or decoded fails its view through
// `on_unreadable` and the run goes on; without one it stops the run, as in render. `on_error`
// is called (host thread) when the run fails, so the caller can stop what submits;
// serve_views still returns only after close(). Blocks the calling thread.
views_result serve_views(const run_plan& plan, const render::tf_request& tf_base, view_queue& q, const view_result_fn& on_view,
                         const view_error_fn& on_unreadable = {}, const std::function<void()>& on_error = {});

// The frame_view of a request (the camera's focus filled as the plan's, the map placed on the
// range the way make_plan places --tf), as frame `frame` of the on-demand run. `previous`
// lends its pre-integration table when the map is the same. Any thread.
std::shared_ptr<const frame_view> view_of(const run_plan& plan, const render::tf_request& tf_base, const view_request& r,
                                          int frame, const frame_view* previous);

}  // namespace tvvr::pipeline
