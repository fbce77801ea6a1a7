// voxel_range, the range scan's SIMD pass, against scan_range, the scalar reference, for every
// scalar type, lengths around the vector widths, unaligned starts, and NaN and infinities.
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "pipeline/range_scan.hpp"
#include "volume/series.hpp"

using namespace tvvr;

namespace {

// n values of type T drawn from rng, with NaN, +inf and -inf sprinkled in for floats (one in
// `special` of them; 0: none), as bytes in native order after `skew` bytes of padding.
template <class T>
std::vector<std::byte> values(std::mt19937& rng, std::size_t n, std::size_t skew, int special) {
    std::vector<std::byte> out(skew + n * sizeof(T));
    for (std::size_t i = 0; i < n; ++i) {
        T x;
        if constexpr (std::is_floating_point_v<T>) {
            x = static_cast<T>(std::uniform_real_distribution<double>(-1e6, 1e6)(rng));
            if (special > 0 && static_cast<int>(rng() % static_cast<unsigned>(special)) == 0) {
                const T s[] = {std::numeric_limits<T>::quiet_NaN(), std::numeric_limits<T>::infinity(),
                               -std::numeric_limits<T>::infinity()};
                x = s[rng() % 3];
            }
        } else {
            x = static_cast<T>(std::uniform_int_distribution<long long>(std::numeric_limits<T>::lowest(),
                                                                        std::numeric_limits<T>::max())(rng));
        }
        std::memcpy(out.data() + skew + i * sizeof(T), &x, sizeof(T));
    }
    return out;
}

template <class T>
void check_type(scalar_type type) {
    std::mt19937 rng(29);
    for (std::size_t n : {0u, 1u, 2u, 3u, 7u, 15u, 16u, 17u, 31u, 33u, 63u, 64u, 65u, 129u, 1000u, 4099u})
        for (std::size_t skew : {std::size_t{0}, std::size_t{1}, sizeof(T)})
            for (int special : {0, 2, 50}) {
                const auto bytes = values<T>(rng, n, skew, special);
                const std::span<const std::byte> v(bytes.data() + skew, n * sizeof(T));
                const value_range want = scan_range(v, type), got = pipeline::voxel_range(v, type);
                BOOST_TEST_CONTEXT("type " << scalar_name(type) << ", " << n << " values from byte " << skew
                                           << ", one in " << special << " not finite") {
                    BOOST_TEST(got.lo == want.lo);
                    BOOST_TEST(got.hi == want.hi);
                }
            }
}

}  // namespace

BOOST_AUTO_TEST_CASE(the_simd_scan_gives_the_scalar_scans_range_for_every_type_length_and_start) {
    check_type<std::int8_t>(scalar_type::i8);
    check_type<std::uint8_t>(scalar_type::u8);
    check_type<std::int16_t>(scalar_type::i16);
    check_type<std::uint16_t>(scalar_type::u16);
    check_type<std::int32_t>(scalar_type::i32);
    check_type<std::uint32_t>(scalar_type::u32);
    check_type<float>(scalar_type::f32);
    check_type<double>(scalar_type::f64);
}

BOOST_AUTO_TEST_CASE(a_step_with_no_finite_value_scans_as_zero_to_one_and_an_extreme_in_the_last_lane_counts) {
    std::vector<float> v(1024, std::numeric_limits<float>::quiet_NaN());
    v[5] = std::numeric_limits<float>::infinity();
    auto r = pipeline::voxel_range(std::as_bytes(std::span(v)), scalar_type::f32);
    BOOST_TEST(r.lo == 0.0);
    BOOST_TEST(r.hi == 1.0);
    // The only finite values sit in the last vector's last lane and in the scalar tail.
    v[1023] = -3.5f;
    v[1015] = 7.25f;
    r = pipeline::voxel_range(std::as_bytes(std::span(v)), scalar_type::f32);
    BOOST_TEST(r.lo == -3.5);
    BOOST_TEST(r.hi == 7.25);
    // The largest finite float is a value, not an infinity.
    v[0] = std::numeric_limits<float>::max();
    r = pipeline::voxel_range(std::as_bytes(std::span(v)), scalar_type::f32);
    BOOST_TEST(r.hi == static_cast<double>(std::numeric_limits<float>::max()));
}
