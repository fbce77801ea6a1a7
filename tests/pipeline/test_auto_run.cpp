// -L auto as one run: the calibration's frames are the run's own (each written once, equal to the
// single-node frame), the cache is found, used, refused when stale or foreign, and a forced
// change of L between frames loses and duplicates nothing.
#include <boost/test/unit_test.hpp>

#include <functional>
#include <set>

#include "fixture.hpp"
#include "metrics/metrics.hpp"
#include "pipeline/auto_run.hpp"

using namespace tvvr;
using namespace tvvr::testing;
namespace utf = boost::unit_test;

namespace {

struct auto_fixture {
    temp_dir dir;
    series s;
    std::vector<tvvr::image> reference;
    static constexpr int steps = 24;
    auto_fixture() {
        write_synth_series(dir.path() / "s", {16, 16, 16}, scalar_type::f32, steps);
        s = open_series({(dir.path() / "s").string()});
        for (int i = 0; i < steps; ++i) reference.push_back(reference_frame(s, i, small_options(1, 1)));
    }
    // Runs -L auto at P = 2, writing PNG frames to out/, keeping every assembled frame.
    pipeline::result run(pipeline::regroup_settings set, std::map<int, tvvr::image>& frames, int& twice,
                              const std::function<int(int, int)>& force = {}) {
        auto o = small_options(2, 0);  // -L auto
        o.output.write_frames = true;
        o.output.out_dir = dir.path() / "out";
        o.output.format = pipeline::frame_format::png;
        pipeline::run_hooks hooks;
        hooks.on_image = [&](int step, const tvvr::image& img) {
            if (!frames.emplace(step, img).second) ++twice;
        };
        if (set.cache.empty()) set.cache = dir.path() / "cache";
        o.flow.regroup = set;
        hooks.force_partitions = force;
        pipeline::result r = pipeline::run_animation(pipeline::make_plan(s, o), {}, hooks);
        BOOST_TEST_REQUIRE(r.regroup.has_value());  // -L auto reports what its policy did
        return r;
    }
    void check_once_and_equal(const pipeline::result& r, const std::map<int, tvvr::image>& frames, int twice) {
        BOOST_TEST(!r.error);
        BOOST_TEST(twice == 0);
        BOOST_TEST(frames.size() == static_cast<std::size_t>(steps));
        for (const auto& [step, img] : frames) {
            const float diff = max_difference(img, reference[static_cast<std::size_t>(step)]);
            BOOST_TEST(diff <= 1e-5f, "step " << step << " differs by " << diff);
        }
        std::set<int> logged;
        for (const auto& f : r.log.frames) BOOST_TEST(logged.insert(f.step).second, "step " << f.step << " logged twice");
        BOOST_TEST(logged.size() == static_cast<std::size_t>(steps));
        int files = 0;
        for (const auto& e : std::filesystem::directory_iterator(dir.path() / "out")) files += e.path().extension() == ".png";
        BOOST_TEST(files == steps);
        // One clock for the whole run: the merged log is a valid run log.
        const auto d = metrics::derive(r.log);
        BOOST_TEST(d.node_utilisation <= 1.0);
        BOOST_TEST(d.overall_s >= d.startup_latency_s);
    }
};

}  // namespace

BOOST_AUTO_TEST_SUITE(auto_run)

BOOST_AUTO_TEST_CASE(the_calibration_renders_the_runs_first_frames_once_each, *utf::timeout(120)) {
    auto_fixture fx;
    std::map<int, tvvr::image> frames;
    int twice = 0;
    const auto r = fx.run({}, frames, twice);
    fx.check_once_and_equal(r, frames, twice);
    BOOST_TEST(static_cast<int>(r.regroup->cache) == static_cast<int>(model::cache_status::missing));
    // The calibration rendered frames under L = 2, then L = 1 (the largest bricks first), and
    // those are frames of the run.
    BOOST_TEST(r.regroup->calibration_frames >= 3);
    BOOST_TEST(r.regroup->calibration_frames < auto_fixture::steps);
    BOOST_TEST(r.log.frames[0].partitions == 2);
    BOOST_TEST(r.log.frames[static_cast<std::size_t>(r.regroup->calibration_frames - 1)].partitions == 1);
    for (std::size_t i = static_cast<std::size_t>(r.regroup->calibration_frames); i < r.log.frames.size(); ++i)
        BOOST_TEST(r.log.frames[i].partitions >= 1);
    BOOST_TEST(std::filesystem::exists(r.regroup->cache_file));
}

BOOST_AUTO_TEST_CASE(a_cached_calibration_is_found_used_and_refused_when_stale_or_foreign, *utf::timeout(180)) {
    auto_fixture fx;
    {
        std::map<int, tvvr::image> frames;
        int twice = 0;
        (void)fx.run({}, frames, twice);  // measures and stores
    }
    {
        std::map<int, tvvr::image> frames;
        int twice = 0;
        const auto r = fx.run({}, frames, twice);
        BOOST_TEST(static_cast<int>(r.regroup->cache) == static_cast<int>(model::cache_status::used));
        BOOST_TEST(r.regroup->cache_warning.empty());
        BOOST_TEST(r.regroup->calibration_frames == 0);
        BOOST_TEST(r.log.frames.front().partitions == r.regroup->initial_L);  // chosen before the first frame
        fx.check_once_and_equal(r, frames, twice);
    }
    {
        pipeline::regroup_settings stale;
        stale.cache_max_age_s = -1;  // anything written is older than that
        std::map<int, tvvr::image> frames;
        int twice = 0;
        const auto r = fx.run(stale, frames, twice);
        BOOST_TEST(static_cast<int>(r.regroup->cache) == static_cast<int>(model::cache_status::stale));
        BOOST_TEST(r.regroup->cache_warning.find("stale") != std::string::npos);
        BOOST_TEST(r.regroup->calibration_frames > 0);
        fx.check_once_and_equal(r, frames, twice);
    }
    {
        // Another machine's file (a different key) under this run's name.
        const auto key = pipeline::cache_key_of(pipeline::make_plan(fx.s, small_options(2, 0)));
        auto other = key;
        other[0].second = "elsewhere";
        model::cached_calibration e;
        e.cal.set(1, {1.0, 2.0, 0.5});
        e.cal.set(2, {1.0, 2.0, 0.5});
        e.written = std::chrono::duration_cast<std::chrono::seconds>(std::chrono::system_clock::now().time_since_epoch()).count();
        const auto cache = fx.dir.path() / "cache";
        model::store_cached(cache, other, e);
        std::filesystem::rename(model::cache_file(cache, other), model::cache_file(cache, key));
        std::map<int, tvvr::image> frames;
        int twice = 0;
        const auto r = fx.run({}, frames, twice);
        BOOST_TEST(static_cast<int>(r.regroup->cache) == static_cast<int>(model::cache_status::foreign));
        BOOST_TEST(r.regroup->cache_warning.find(model::cache_file(cache, key).string()) != std::string::npos);
        BOOST_TEST(r.regroup->calibration_frames > 0);
        fx.check_once_and_equal(r, frames, twice);
    }
    {
        pipeline::regroup_settings again;
        again.recalibrate = true;
        std::map<int, tvvr::image> frames;
        int twice = 0;
        const auto r = fx.run(again, frames, twice);
        BOOST_TEST(r.regroup->calibration_frames > 0);  // --recalibrate: the cache is not read
    }
}

BOOST_AUTO_TEST_CASE(a_forced_change_of_l_mid_run_loses_and_duplicates_nothing, *utf::timeout(120)) {
    auto_fixture fx;
    std::map<int, tvvr::image> frames;
    int twice = 0;
    // At every point where it may, the run moves to the other L.
    const auto r = fx.run({}, frames, twice, [](int, int L) { return L == 1 ? 2 : 1; });
    fx.check_once_and_equal(r, frames, twice);
    BOOST_TEST(r.regroup->changes.size() >= 2u);
    // Each change shows in the frames' L column, at the frame where it happened.
    for (const auto& c : r.regroup->changes) {
        BOOST_TEST_REQUIRE(c.after_frames < auto_fixture::steps);
        BOOST_TEST(r.log.frames[static_cast<std::size_t>(c.after_frames)].partitions == c.to);
        BOOST_TEST(r.log.frames[static_cast<std::size_t>(c.after_frames - 1)].partitions == c.from);
    }
}

BOOST_AUTO_TEST_SUITE_END()
