// Views on demand (pipeline/on_demand.hpp): the pipeline's nodes render each requested view as
// one brick renders it alone, at every node count, and the queue is latest-wins.
#include <boost/test/unit_test.hpp>

#include <future>
#include <map>
#include <thread>

#include "fixture.hpp"
#include "pipeline/on_demand.hpp"

using namespace tvvr;
using namespace tvvr::testing;

namespace {

struct view_series {
    temp_dir dir;
    series s;
    view_series() {
        write_synth_series(dir.path() / "plain", {21, 18, 24}, scalar_type::f32, 5);
        s = open_series({(dir.path() / "plain").string()});
    }
};

// Runs serve_views on a thread of its own; results come back through promises, one per ticket.
struct on_demand_run {
    pipeline::view_queue queue;
    std::map<std::uint64_t, std::promise<tvvr::image>> waiting;  // filled before each submit
    pipeline::views_result result;
    std::thread host;
    on_demand_run(const pipeline::run_plan& plan, const render::tf_request& tf) {
        host = std::thread([this, &plan, &tf] {
            result = pipeline::serve_views(plan, tf, queue, [this](std::uint64_t ticket, bool, tvvr::image&& img, const pipeline::view_times&) {
                waiting.at(ticket).set_value(std::move(img));
            });
        });
    }
    // The frame of `r` (its ticket's), once the nodes rendered it.
    tvvr::image view(pipeline::view_request r) {
        std::future<tvvr::image> f = waiting[r.ticket].get_future();  // before submit: the host may answer at once
        queue.submit(std::move(r));
        return f.get();
    }
    void end() {
        queue.close();
        host.join();
    }
};

}  // namespace

BOOST_AUTO_TEST_CASE(views_on_demand_equal_the_single_brick_render_at_1_2_3_4_5_7_8_nodes) {
    const view_series data;
    struct asked {
        int step;
        double azimuth, zoom;
        std::optional<value_range> range;
    };
    // The third view shows the second's step and range under a new camera: with L = 1 its group
    // keeps the bricks (no voxels sent); the fifth changes the range of a step seen before.
    const std::vector<asked> views{{0, 10, 1, {}}, {3, 50, 1, {}}, {3, 120, 1.3, {}}, {1, 200, 1, {}}, {1, 200, 1, value_range{0.2, 0.7}}, {4, -30, 1, {}}};
    for (const auto& [P, L] : {std::pair{1, 1}, {2, 1}, {3, 1}, {4, 2}, {5, 1}, {7, 1}, {8, 2}, {4, 4}}) {
        auto o = small_options(P, L);
        o.view.camera.orbit_deg_per_frame = 0;
        o.io.readahead = 0;  // no read-ahead: the steps read are the views' own, two kept (K + 2)
        const pipeline::run_plan plan = pipeline::make_plan(data.s, o);
        on_demand_run run(plan, o.view.transfer_function);
        std::uint64_t ticket = 0;
        for (const asked& a : views) {
            pipeline::view_request r;
            r.ticket = ++ticket;
            r.step = a.step;
            r.camera = o.view.camera;
            r.camera.azimuth_deg = a.azimuth;
            r.camera.zoom = a.zoom;
            r.tf = o.view.transfer_function.preset_or_path;
            r.range = a.range;
            const tvvr::image got = run.view(r);
            auto ref_options = o;
            ref_options.view.camera = r.camera;
            ref_options.view.range = a.range;
            const float diff = max_difference(got, reference_frame(data.s, a.step, ref_options));
            BOOST_TEST(diff <= 1e-5f, "P=" << P << " L=" << L << " view " << ticket << " differs by " << diff);
        }
        run.end();
        BOOST_TEST(!run.result.error);
        BOOST_TEST(run.result.views == views.size());
        BOOST_TEST(run.result.steps_read == 4u);  // 0, 3, 1, 4: the views of a step kept in memory read nothing
    }
}

BOOST_AUTO_TEST_CASE(a_request_put_while_another_waits_replaces_it_and_only_an_asker_that_waits_is_told) {
    const view_series data;
    auto o = small_options(2, 1);
    const pipeline::run_plan plan = pipeline::make_plan(data.s, o);
    pipeline::view_queue queue;
    auto request = [&](std::uint64_t ticket, bool answer, int step) {
        pipeline::view_request r;
        r.ticket = ticket;
        r.answer = answer;
        r.step = step;
        r.camera = o.view.camera;
        r.tf = o.view.transfer_function.preset_or_path;
        return r;
    };
    // All three wait before the host starts: it takes only the newest.
    queue.submit(request(1, true, 0));
    queue.submit(request(2, false, 1));
    queue.submit(request(3, true, 2));
    std::vector<std::pair<std::uint64_t, int>> told;  // ticket, image width (0: superseded)
    std::promise<void> rendered;
    pipeline::views_result result;
    std::thread host([&] {
        result = pipeline::serve_views(plan, o.view.transfer_function, queue, [&](std::uint64_t ticket, bool, tvvr::image&& img, const pipeline::view_times&) {
            told.emplace_back(ticket, img.width);
            if (img.width > 0) rendered.set_value();
        });
    });
    rendered.get_future().wait();
    queue.close();
    host.join();
    BOOST_TEST(!result.error);
    BOOST_TEST(told == (std::vector<std::pair<std::uint64_t, int>>{{1, 0}, {3, o.view.camera.width}}));
    BOOST_TEST(result.views == 1u);
    BOOST_TEST(result.superseded == 1u);
    BOOST_TEST(result.steps_read == 1u);  // only the step of the view rendered
}

BOOST_AUTO_TEST_CASE(closing_a_queue_that_never_got_a_request_ends_the_nodes_cleanly) {
    const view_series data;
    auto o = small_options(3, 1);
    const pipeline::run_plan plan = pipeline::make_plan(data.s, o);
    pipeline::view_queue queue;
    queue.close();  // before the host attaches: it must still see it
    const pipeline::views_result r = pipeline::serve_views(plan, o.view.transfer_function, queue, [](std::uint64_t, bool, tvvr::image&&, const pipeline::view_times&) {});
    BOOST_TEST(!r.error);
    BOOST_TEST(r.views == 0u);
    BOOST_TEST(r.steps_read == 0u);
}
