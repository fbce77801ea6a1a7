// The init stage: normalization and central-difference gradients, in one brick and across bricks.
#include <boost/test/unit_test.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <utility>
#include <vector>

#include "common/error.hpp"
#include "render/brick.hpp"
#include "render/testing_fields.hpp"
#include "volume/decompose.hpp"

using namespace tvvr;
using namespace tvvr::render;

BOOST_AUTO_TEST_SUITE(init)

BOOST_AUTO_TEST_CASE(gradients_of_a_linear_field_are_exact_at_brick_faces_too) {
    const dims3 d{20, 18, 16};
    const double ax = 0.5, ay = -1.25, az = 2.0;
    const auto field = testing::sample_field(d, [&](double x, double y, double z) { return static_cast<float>(ax * x + ay * y + az * z); });
    const value_range range{-25.0, 45.0};  // the field spans [-21.25, 39.5]: no clamping
    const double span = range.hi - range.lo;
    const brick whole = init_brick(testing::extract(field, d, box3::whole(d)), scalar_type::f32, box3::whole(d), box3::whole(d), d, range);
    const decomposition dec = decompose(d, 5);
    for (int i = 0; i < dec.size(); ++i) {
        const box3 db = dec.data_box(i);
        const brick b = init_brick(testing::extract(field, d, db), scalar_type::f32, db, dec.cores[static_cast<std::size_t>(i)], d, range);
        const box3& core = dec.cores[static_cast<std::size_t>(i)];
        // The voxels a sample of this brick can read: core.lo .. core.hi, clamped to the volume.
        for (std::int64_t z = core.lo[2]; z <= std::min(core.hi[2], d.z - 1); ++z)
            for (std::int64_t y = core.lo[1]; y <= std::min(core.hi[1], d.y - 1); ++y)
                for (std::int64_t x = core.lo[0]; x <= std::min(core.hi[0], d.x - 1); ++x) {
                    const auto g = b.gradient(x, y, z);
                    const auto w = whole.gradient(x, y, z);
                    BOOST_TEST(g[0] == w[0]);
                    BOOST_TEST(g[1] == w[1]);
                    BOOST_TEST(g[2] == w[2]);
                    BOOST_TEST(b.sampled_value(x, y, z) == whole.sampled_value(x, y, z));
                    // Half precision: 11 significant bits.
                    BOOST_TEST(g[0] == ax / span, boost::test_tools::tolerance(2e-3));
                    BOOST_TEST(g[1] == ay / span, boost::test_tools::tolerance(2e-3));
                    BOOST_TEST(g[2] == az / span, boost::test_tools::tolerance(2e-3));
                }
    }
}

BOOST_AUTO_TEST_CASE(values_map_linearly_from_the_range_and_clamp) {
    const dims3 d{3, 1, 1};
    const std::uint16_t raw[3] = {100, 600, 2000};
    const auto bytes = std::as_bytes(std::span(raw));
    const brick b = init_brick(bytes, scalar_type::u16, box3::whole(d), box3::whole(d), d, {100, 1100});
    // The value codes: round(v * value_scale), decoded exactly to 0, 1/2 and 1.
    BOOST_TEST(b.voxels[0][3] == 0u);
    BOOST_TEST(b.voxels[1][3] == 32767u);
    BOOST_TEST(b.voxels[2][3] == 65534u);
    BOOST_TEST(b.sampled_value(0, 0, 0) == 0.0f);
    BOOST_TEST(b.sampled_value(2, 0, 0) == 1.0f);
}

BOOST_AUTO_TEST_CASE(voxel_words_hold_the_value_to_16_bits_and_nan_as_the_nan_code) {
    // 80^3: the voxel words (4 MB) take uninitialized_allocator's huge-page path.
    const dims3 d{80, 80, 80};
    auto field = testing::sample_field(d, [](double x, double y, double z) { return static_cast<float>(std::sin(0.37 * x + 0.11 * y) * std::cos(0.05 * z)); });
    field[0] = std::numeric_limits<float>::quiet_NaN();
    field[1] = std::numeric_limits<float>::infinity();
    const brick b = init_brick(testing::extract(field, d, box3::whole(d)), scalar_type::f32, box3::whole(d), box3::whole(d), d, {-1, 1});
    BOOST_TEST(reinterpret_cast<std::uintptr_t>(b.voxels.data()) % (std::uintptr_t{2} << 20) == 0u);
    BOOST_TEST(std::isnan(b.sampled_value(0, 0, 0)));
    BOOST_TEST(std::isnan(b.sampled_value(1, 0, 0)));
    // The normalized value, as init computes it: (v - lo) * (1 / span) in float, clamped.
    auto normalized = [&](std::int64_t x, std::int64_t y, std::int64_t z) {
        const float v = field[static_cast<std::size_t>(x + d.x * (y + d.y * z))];
        return std::clamp((v - (-1.0f)) * static_cast<float>(1.0 / 2.0), 0.0f, 1.0f);
    };
    double worst = 0;
    for (std::int64_t z = 0; z < d.z; ++z)
        for (std::int64_t y = 0; y < d.y; ++y)
            for (std::int64_t x = (y == 0 && z == 0) ? 2 : 0; x < d.x; ++x)
                worst = std::max(worst, std::abs(double(b.sampled_value(x, y, z)) - double(normalized(x, y, z))));
    BOOST_TEST(worst <= 0.5 / brick::value_scale + 1e-7);
    BOOST_TEST(worst > 0.0);  // it is quantized
    // The gradient lanes are untouched by the value in lane 3.
    const auto g = b.gradient(40, 40, 40);
    const float v = normalized(41, 40, 40) - normalized(39, 40, 40);
    BOOST_TEST(g[0] == 0.5f * v, boost::test_tools::tolerance(2e-3f));
}

BOOST_AUTO_TEST_CASE(a_raw_buffer_of_the_wrong_size_is_a_clear_error) {
    const dims3 d{4, 4, 4};
    std::vector<std::byte> raw(10);
    BOOST_CHECK_EXCEPTION(init_brick(raw, scalar_type::f32, box3::whole(d), box3::whole(d), d, {0, 1}), tvvr::error,
                          [](const tvvr::error& e) { return std::string(e.what()).find("need 256") != std::string::npos; });
}

// A node reads its brick straight out of the step the host read (bricks: a view, no cut copy):
// the oracle is the brick from a copy of the same box, which must be the same bit for bit (voxel
// words, macro cells, the NaN counts), in both voxel orders, on both value scales, for every
// brick of decompositions into 1, 3 and 5, NaN voxels included.
BOOST_AUTO_TEST_CASE(a_brick_read_through_a_view_of_the_whole_volume_equals_the_brick_of_its_copied_box) {
    const dims3 d{37, 29, 23};
    auto field = testing::vortex_rings(d, 0.3);
    for (std::size_t i = 0; i < field.size(); i += 499) field[i] = std::numeric_limits<float>::quiet_NaN();
    for (std::size_t i = 13; i < field.size(); i += 211) field[i] = 0.0f;  // masked on the log scale
    const std::span<const std::byte> all = std::as_bytes(std::span<const float>(field));
    int bricks = 0;
    for (int n : {1, 3, 5}) {
        const decomposition dec = decompose(d, n);
        for (int i = 0; i < dec.size(); ++i) {
            const box3 db = dec.data_box(i), core = dec.cores[static_cast<std::size_t>(i)];
            const auto at = static_cast<std::size_t>(db.lo[0] + d.x * (db.lo[1] + d.y * db.lo[2])) * sizeof(float);
            const voxel_view view{all.subspan(at), d.x, d.x * d.y};
            for (voxel_order order : {voxel_order::linear, voxel_order::blocked})
                for (value_scale scale : {value_scale::linear, value_scale::log}) {
                    const value_range range = scale == value_scale::log ? value_range{1e-3, 1.0} : value_range{0.05, 0.9};
                    const brick cut = init_brick(testing::extract(field, d, db), scalar_type::f32, db, core, d, range, order, scale);
                    brick viewed;
                    init_brick(viewed, view, scalar_type::f32, db, core, d, range, order, scale);
                    BOOST_TEST_REQUIRE(viewed.voxels.size() == cut.voxels.size());
                    // Every voxel's word (blocked order pads the box to whole blocks: those words
                    // are never written, never read, and not compared).
                    std::size_t differ = 0;
                    for (std::int64_t z = db.lo[2]; z < db.hi[2]; ++z)
                        for (std::int64_t y = db.lo[1]; y < db.hi[1]; ++y)
                            for (std::int64_t x = db.lo[0]; x < db.hi[0]; ++x) {
                                const std::size_t w = cut.word_index_global(x, y, z);
                                differ += std::memcmp(&viewed.voxels[w], &cut.voxels[w], sizeof(half4)) != 0 ? 1 : 0;
                            }
                    BOOST_TEST(differ == 0u, "brick " << i << " of " << n << ", order " << static_cast<int>(order) << ", scale "
                                                      << static_cast<int>(scale) << ": " << differ << " voxel words differ");
                    BOOST_TEST(viewed.cell_range == cut.cell_range);
                    BOOST_TEST(viewed.nonfinite == cut.nonfinite);
                    BOOST_TEST(viewed.has_nan == cut.has_nan);
                    ++bricks;
                }
        }
    }
    BOOST_TEST(bricks == 4 * (1 + 3 + 5));
}

BOOST_AUTO_TEST_CASE(a_view_too_short_for_its_box_is_a_clear_error) {
    const dims3 d{8, 8, 8};
    std::vector<float> field(static_cast<std::size_t>(d.count()), 0.5f);
    const box3 box{{2, 2, 2}, {6, 6, 6}};
    const auto all = std::as_bytes(std::span<const float>(field));
    const auto at = static_cast<std::size_t>(2 + 8 * (2 + 8 * 2)) * sizeof(float);
    brick b;
    // The box's last voxel lies 3 + 3 * 8 + 3 * 64 voxels past its first: one voxel short.
    const voxel_view short_view{all.subspan(at, (3 + 3 * 8 + 3 * 64) * sizeof(float)), 8, 64};
    BOOST_CHECK_EXCEPTION(init_brick(b, short_view, scalar_type::f32, box, box, d, {0, 1}), tvvr::error,
                          [](const tvvr::error& e) { return std::string(e.what()).find("does not hold it") != std::string::npos; });
    // Rows closer than the box's width would overlap.
    const voxel_view overlapping{all.subspan(at), 3, 64};
    BOOST_CHECK_THROW(init_brick(b, overlapping, scalar_type::f32, box, box, d, {0, 1}), tvvr::error);
    init_brick(b, voxel_view{all.subspan(at, (4 + 3 * 8 + 3 * 64) * sizeof(float)), 8, 64}, scalar_type::f32, box, box, d, {0, 1});
    BOOST_TEST(b.sampled_value(3, 3, 3) == 0.5f, boost::test_tools::tolerance(1e-4f));
}

// The macro cells' ranges (empty-space skipping's only input) equal a brute-force min and max over
// each cell's window of voxels (local [8c - 1, 8c + 10), clamped to the data box), NaN voxels left
// out, in both voxel orders, for the whole volume and for the bricks of a decomposition.
BOOST_AUTO_TEST_CASE(macro_cell_ranges_are_the_min_and_max_over_each_cells_window) {
    const dims3 d{37, 29, 23};
    auto field = testing::vortex_rings(d, 0.3);
    for (std::size_t i = 0; i < field.size(); i += 997) field[i] = std::numeric_limits<float>::quiet_NaN();
    const value_range range{0.05, 0.9};  // some values clamp at both ends
    auto normalized = [&](std::int64_t x, std::int64_t y, std::int64_t z) {
        const float v = field[static_cast<std::size_t>(x + d.x * (y + d.y * z))];
        const float scale = static_cast<float>(1.0 / (range.hi - range.lo)), offset = static_cast<float>(range.lo);
        return std::isfinite(v) ? std::clamp((v - offset) * scale, 0.0f, 1.0f) : std::numeric_limits<float>::quiet_NaN();
    };
    const decomposition dec = decompose(d, 3);
    std::vector<std::pair<box3, box3>> boxes{{box3::whole(d), box3::whole(d)}};
    for (int i = 0; i < dec.size(); ++i) boxes.emplace_back(dec.data_box(i), dec.cores[static_cast<std::size_t>(i)]);
    for (const auto& [db, core] : boxes)
        for (voxel_order order : {voxel_order::linear, voxel_order::blocked}) {
            const brick b = init_brick(testing::extract(field, d, db), scalar_type::f32, db, core, d, range, order);
            std::size_t wrong = 0, cells = 0;
            for (std::int64_t cz = 0; cz < b.cells[2]; ++cz)
                for (std::int64_t cy = 0; cy < b.cells[1]; ++cy)
                    for (std::int64_t cx = 0; cx < b.cells[0]; ++cx) {
                        float lo = 1.0f, hi = 0.0f;
                        const std::int64_t c[3] = {cx, cy, cz};
                        std::int64_t a0[3], a1[3];
                        for (int a = 0; a < 3; ++a) {
                            a0[a] = std::max<std::int64_t>(8 * c[a] - 1, 0);
                            a1[a] = std::min<std::int64_t>(8 * c[a] + 10, b.size[a]);
                        }
                        for (std::int64_t z = a0[2]; z < a1[2]; ++z)
                            for (std::int64_t y = a0[1]; y < a1[1]; ++y)
                                for (std::int64_t x = a0[0]; x < a1[0]; ++x) {
                                    const float v = normalized(db.lo[0] + x, db.lo[1] + y, db.lo[2] + z);
                                    if (std::isnan(v)) continue;
                                    lo = std::min(lo, v);
                                    hi = std::max(hi, v);
                                }
                        const auto& r = b.cell_range[static_cast<std::size_t>(cx + b.cells[0] * (cy + b.cells[1] * cz))];
                        wrong += (r[0] != lo || r[1] != hi) ? 1 : 0;
                        ++cells;
                    }
            BOOST_TEST_CONTEXT("data box starting at " << db.lo[0] << "," << db.lo[1] << "," << db.lo[2]
                                                       << (order == voxel_order::blocked ? ", blocked" : ", linear")) {
                BOOST_TEST(cells == static_cast<std::size_t>(b.cells[0] * b.cells[1] * b.cells[2]));
                BOOST_TEST(cells > 1u);
                BOOST_TEST(wrong == 0u);
            }
        }
}

BOOST_AUTO_TEST_CASE(the_log_scale_maps_log10_of_values_masks_those_at_or_below_zero_and_bricks_agree) {
    // 1e-12 .. 1e-2: log10 from -12 to -2, so 1e-7 sits halfway and 1e-11 at a tenth.
    const dims3 d{6, 1, 1};
    const float raw[6] = {1e-12f, 1e-7f, 1e-11f, 0.0f, -3.0f, 1.0f};
    const brick b = init_brick(std::as_bytes(std::span(raw)), scalar_type::f32, box3::whole(d), box3::whole(d), d, {1e-12, 1e-2},
                               voxel_order::linear, value_scale::log);
    BOOST_TEST(b.sampled_value(0, 0, 0) == 0.0f);
    BOOST_TEST(b.sampled_value(1, 0, 0) == 0.5f, boost::test_tools::tolerance(1e-4f));
    BOOST_TEST(b.sampled_value(2, 0, 0) == 0.1f, boost::test_tools::tolerance(1e-4f));
    BOOST_TEST(std::isnan(b.sampled_value(3, 0, 0)));  // 0 and -3 have no logarithm: masked
    BOOST_TEST(std::isnan(b.sampled_value(4, 0, 0)));
    BOOST_TEST(b.sampled_value(5, 0, 0) == 1.0f);  // above the range: clamped, as on the linear scale
    BOOST_TEST(b.nonfinite == 2u);
    BOOST_TEST(b.has_nan);
    // The same values on the linear scale: nothing masked.
    const brick lin = init_brick(std::as_bytes(std::span(raw)), scalar_type::f32, box3::whole(d), box3::whole(d), d, {1e-12, 1e-2});
    BOOST_TEST(lin.nonfinite == 0u);

    // A field over eight decades with zeros in it, in 5 bricks: every voxel word equals the whole
    // volume's, and each masked voxel is counted once over the bricks' cores.
    const dims3 v{21, 17, 13};
    const auto field = testing::sample_field(v, [](double x, double y, double z) {
        return (x + y + z) < 4 ? 0.0f : static_cast<float>(std::pow(10.0, -10.0 + 8.0 * x / 20.0) * (1 + 0.1 * y + 0.05 * z));
    });
    const value_range range{1e-10, 1.0};
    const brick whole = init_brick(testing::extract(field, v, box3::whole(v)), scalar_type::f32, box3::whole(v), box3::whole(v), v, range,
                                   voxel_order::linear, value_scale::log);
    std::uint64_t zeros = 0;
    for (float f : field) zeros += f <= 0 ? 1 : 0;
    BOOST_TEST_REQUIRE(zeros > 0u);
    BOOST_TEST(whole.nonfinite == zeros);
    const decomposition dec = decompose(v, 5);
    std::uint64_t counted = 0;
    for (int i = 0; i < dec.size(); ++i) {
        const box3 db = dec.data_box(i);
        const box3& core = dec.cores[static_cast<std::size_t>(i)];
        const brick bi = init_brick(testing::extract(field, v, db), scalar_type::f32, db, core, v, range, voxel_order::linear, value_scale::log);
        counted += bi.nonfinite;
        for (std::int64_t z = core.lo[2]; z <= std::min(core.hi[2], v.z - 1); ++z)
            for (std::int64_t y = core.lo[1]; y <= std::min(core.hi[1], v.y - 1); ++y)
                for (std::int64_t x = core.lo[0]; x <= std::min(core.hi[0], v.x - 1); ++x) {
                    const auto& w = whole.voxels[whole.word_index_global(x, y, z)];
                    const auto& o = bi.voxels[bi.word_index_global(x, y, z)];
                    BOOST_TEST(std::memcmp(&w, &o, sizeof w) == 0, "voxel " << x << "," << y << "," << z);
                }
    }
    BOOST_TEST(counted == zeros);
}

BOOST_AUTO_TEST_SUITE_END()
