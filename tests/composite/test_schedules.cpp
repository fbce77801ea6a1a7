// Schedules, the over operator and visibility order, each against a hand-computed answer.
#include <boost/test/unit_test.hpp>

#include <algorithm>
#include <numeric>

#include "common/error.hpp"
#include "composite/blend.hpp"
#include "frames.hpp"

using namespace tvvr;
using namespace tvvr::composite;

namespace {
std::vector<int> identity(int n) {
    std::vector<int> v(static_cast<std::size_t>(n));
    std::iota(v.begin(), v.end(), 0);
    return v;
}
}  // namespace

BOOST_AUTO_TEST_SUITE(schedules)

BOOST_AUTO_TEST_CASE(over_of_two_premultiplied_pixels_matches_the_hand_computed_answer) {
    std::vector<float> acc{0.2f, 0.1f, 0.0f, 0.5f};
    const std::vector<float> behind{0.4f, 0.4f, 0.4f, 0.8f};
    blend_under(acc, behind);
    BOOST_TEST(acc[0] == 0.4f, boost::test_tools::tolerance(1e-6f));
    BOOST_TEST(acc[3] == 0.9f, boost::test_tools::tolerance(1e-6f));
    std::vector<float> back{0.4f, 0.4f, 0.4f, 0.8f};
    blend_over(std::vector<float>{0.2f, 0.1f, 0.0f, 0.5f}, back);
    BOOST_TEST(back[1] == 0.3f, boost::test_tools::tolerance(1e-6f));
    BOOST_TEST(back[3] == 0.9f, boost::test_tools::tolerance(1e-6f));
}

BOOST_AUTO_TEST_CASE(owned_spans_tile_the_frame_and_bytes_sent_are_n_minus_1_frames) {
    const std::int64_t pixels = 97 * 61;  // not divisible by any group size
    for (int n = 1; n <= 8; ++n) {
        std::vector<strategy> kinds{strategy::direct_send};
        if ((n & (n - 1)) == 0) kinds.push_back(strategy::binary_swap);
        for (strategy k : kinds) {
            const auto s = make_schedule(k, identity(n), pixels);
            std::vector<pixel_span> owned;
            for (const auto& r : s.ranks) owned.push_back(r.owned);
            std::sort(owned.begin(), owned.end(), [](auto a, auto b) { return a.begin < b.begin; });
            std::int64_t at = 0;
            for (const auto& o : owned) {
                BOOST_TEST(o.begin == at);
                at = o.end;
            }
            BOOST_TEST(at == pixels);
            // Each rank sends every pixel it will not own: (n - 1) frames in all, 16 bytes a pixel.
            BOOST_TEST(s.bytes_sent() == static_cast<std::uint64_t>((n - 1) * pixels * 16));
        }
    }
}

BOOST_AUTO_TEST_CASE(binary_swap_refuses_a_group_that_is_not_a_power_of_two) {
    BOOST_CHECK_THROW(make_schedule(strategy::binary_swap, identity(6), 100), tvvr::error);
    BOOST_TEST(static_cast<int>(resolve(strategy::automatic, 6)) == static_cast<int>(strategy::direct_send));
    BOOST_TEST(static_cast<int>(resolve(strategy::automatic, 8)) == static_cast<int>(strategy::binary_swap));
}

BOOST_AUTO_TEST_CASE(direct_send_with_odd_groups_and_fewer_pixels_than_ranks_assembles_the_frame) {
    // 7 ranks, 5 pixels: some ranks own nothing. Rank i paints only pixel i % 5, so the oracle is known.
    for (int n : {3, 5, 7}) {
        std::vector<tvvr::image> partials;
        tvvr::image expect(5, 1);
        for (int r = 0; r < n; ++r) {
            tvvr::image im(5, 1);
            const std::size_t px = static_cast<std::size_t>(r % 5);
            im.rgba[4 * px + 0] = 0.1f * static_cast<float>(r + 1);
            im.rgba[4 * px + 3] = 0.5f;
            partials.push_back(im);
        }
        // Visibility order reversed: rank n-1 nearest.
        std::vector<int> order = identity(n);
        std::reverse(order.begin(), order.end());
        for (int p = 0; p < n; ++p) {
            const auto& im = partials[static_cast<std::size_t>(order[static_cast<std::size_t>(p)])];
            blend_under(expect.rgba, im.rgba);
        }
        exchange_record rec;
        const auto frame = run_in_memory(make_schedule(strategy::direct_send, order, 5), partials, &rec);
        for (std::size_t i = 0; i < frame.rgba.size(); ++i) BOOST_TEST(frame.rgba[i] == expect.rgba[i], boost::test_tools::tolerance(1e-6f));
        BOOST_TEST(rec.bytes_sent == static_cast<std::uint64_t>((n - 1) * 5 * 16));
        BOOST_TEST(rec.gather_bytes == 5u * 16u);
    }
}

BOOST_AUTO_TEST_CASE(visibility_order_puts_every_ray_s_bricks_front_to_back) {
    // Oracle: walk rays of the view in small steps; the owner of each point (decompose.hpp's rule)
    // must never be earlier in the order than the owner of a point before it.
    const dims3 d{40, 36, 32};
    for (int n : {2, 3, 5, 7, 8})
        for (double dist : {2.0, 0.6, 0.2})
            for (double az : {0.0, 35.0, 130.0, 250.0}) {
                tvvr::camera_params p;
                p.azimuth_deg = az;
                p.elevation_deg = 20;
                p.distance = dist;
                p.width = p.height = 12;
                const auto cam = render::make_camera(p, d, {1, 1, 1}, 0);
                const auto dec = decompose(d, n);
                const auto order = visibility_order(dec, {cam.ortho, cam.eye, cam.forward});
                BOOST_REQUIRE_EQUAL(order.size(), static_cast<std::size_t>(n));
                std::vector<int> pos(static_cast<std::size_t>(n));
                for (int i = 0; i < n; ++i) pos[static_cast<std::size_t>(order[static_cast<std::size_t>(i)])] = i;
                bool ok = true;
                for (int y = 0; y < p.height; ++y)
                    for (int x = 0; x < p.width; ++x) {
                        const auto r = cam.ray_through(x, y);
                        int last = -1;
                        for (double t = 0; t < 200; t += 0.25) {
                            double q[3];
                            bool in = true;
                            for (int a = 0; a < 3; ++a) {
                                q[a] = r.origin[a] + t * r.dir[a];
                                in = in && q[a] >= 0 && q[a] <= static_cast<double>(d[a] - 1);
                            }
                            if (!in) continue;
                            for (int b = 0; b < n; ++b) {
                                const auto& c = dec.cores[static_cast<std::size_t>(b)];
                                bool owns = true;
                                for (int a = 0; a < 3; ++a)
                                    owns = owns && q[a] >= static_cast<double>(c.lo[a]) &&
                                           (q[a] < static_cast<double>(c.hi[a]) || c.hi[a] == d[a]);
                                if (!owns) continue;
                                ok = ok && pos[static_cast<std::size_t>(b)] >= last;
                                last = pos[static_cast<std::size_t>(b)];
                                break;
                            }
                        }
                    }
                BOOST_TEST_CONTEXT(n << " bricks, distance " << dist << ", azimuth " << az) { BOOST_TEST(ok); }
            }
}

BOOST_AUTO_TEST_SUITE_END()
