// The synthetic field: deterministic, mostly near zero with bright cores, moving over time.
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <cstring>

#include "volume/synth.hpp"

using namespace tvvr;

BOOST_AUTO_TEST_SUITE(synth)

BOOST_AUTO_TEST_CASE(the_same_step_gives_the_same_bytes_and_steps_differ) {
    const dims3 d{32, 32, 32};
    const auto a = synth_step(d, scalar_type::f32, 2, 8);
    BOOST_TEST((a == synth_step(d, scalar_type::f32, 2, 8)));
    BOOST_TEST((a != synth_step(d, scalar_type::f32, 3, 8)));
}

BOOST_AUTO_TEST_CASE(most_voxels_are_near_zero_and_the_cores_are_bright) {
    const dims3 d{48, 48, 48};
    for (int step : {0, 4, 7}) {
        const auto v = synth_step(d, scalar_type::f32, step, 8);
        std::size_t dark = 0;
        float hi = 0;
        for (std::size_t i = 0; i < v.size(); i += 4) {
            float x;
            std::memcpy(&x, v.data() + i, 4);
            dark += x < 0.05f;
            hi = std::max(hi, x);
        }
        BOOST_TEST(dark > static_cast<std::size_t>(d.count()) * 7 / 10, "step " << step << ": " << dark);
        BOOST_TEST(hi > 0.6f);
    }
}

BOOST_AUTO_TEST_CASE(integer_types_map_the_field_to_their_full_range) {
    const dims3 d{16, 16, 16};
    const auto f = synth_step(d, scalar_type::f32, 1, 4);
    const auto u8 = synth_step(d, scalar_type::u8, 1, 4);
    const auto u16 = synth_step(d, scalar_type::u16, 1, 4);
    for (std::size_t i = 0; i < static_cast<std::size_t>(d.count()); i += 37) {
        float x;
        std::memcpy(&x, f.data() + 4 * i, 4);
        std::uint16_t q;
        std::memcpy(&q, u16.data() + 2 * i, 2);
        const float c = std::clamp(x, 0.0f, 1.0f);
        BOOST_TEST(std::abs(std::to_integer<int>(u8[i]) - c * 255) <= 0.5f + 1e-3f);
        BOOST_TEST(std::abs(q - c * 65535) <= 0.5f + 1e-2f);
    }
    // the value at a voxel centre is synth_value there
    float x;
    std::memcpy(&x, f.data() + 4 * ((5 * 16 + 6) * 16 + 7), 4);
    BOOST_TEST(x == synth_value(7.5f / 16, 6.5f / 16, 5.5f / 16, 1.0f / 3));
}

BOOST_AUTO_TEST_CASE(a_step_made_on_several_threads_is_the_field_at_every_voxel_centre) {
    // 4 M voxels and more are made slab by slab on every core: each slab must start at its own
    // voxels, so the bytes are the field's wherever the slabs meet.
    const dims3 d{64, 256, 257};
    const auto f = synth_step(d, scalar_type::f32, 2, 5);
    BOOST_TEST_REQUIRE(f.size() == static_cast<std::size_t>(d.count()) * 4);
    std::size_t wrong = 0;
    for (std::int64_t z = 0; z < d.z; ++z)
        for (std::int64_t y = 0; y < d.y; y += 17)
            for (std::int64_t x = 0; x < d.x; x += 5) {
                float v;
                std::memcpy(&v, f.data() + 4 * static_cast<std::size_t>((z * d.y + y) * d.x + x), 4);
                // the positions as synth_step makes them: the centre times 1 / N
                const float want = synth_value((static_cast<float>(x) + 0.5f) * (1.0f / 64),
                                               (static_cast<float>(y) + 0.5f) * (1.0f / 256),
                                               (static_cast<float>(z) + 0.5f) * (1.0f / 257), 0.5f);
                wrong += v != want;
            }
    BOOST_TEST(wrong == 0u);
}

BOOST_AUTO_TEST_SUITE_END()
