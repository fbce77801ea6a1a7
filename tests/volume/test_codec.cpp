// Brick codecs without the binary: --compress's text, exact round trips of the lossless codec for
// every voxel type, zfp's bounds (accuracy: every value within E; rate: the size zfp_rate_bytes
// says), and a changed byte caught by the checksum.
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <cstring>
#include <vector>

#include "common/error.hpp"
#include "volume/codec.hpp"
#include "volume/synth.hpp"

using namespace tvvr;

namespace {
// A box not a multiple of zfp's 4^3 blocks, as a brick with its ghost layer is.
const box3 odd_box{{3, 0, 5}, {3 + 13, 10, 5 + 7}};

std::vector<std::byte> field_of(scalar_type t) {
    return synth_step({13, 10, 7}, t, 1, 3);  // the synth field: mostly ~0, cores ~1
}
}  // namespace

BOOST_AUTO_TEST_CASE(compress_texts_parse_and_print_back_and_others_are_usage_errors) {
    BOOST_TEST(codec_text(parse_codec("zfp:rate=8")) == "zfp:rate=8");
    BOOST_TEST(codec_text(parse_codec("zfp:rate=2.5")) == "zfp:rate=2.5");
    BOOST_TEST(codec_text(parse_codec("zfp:accuracy=0.001")) == "zfp:accuracy=0.001");
    BOOST_TEST(codec_text(parse_codec("lossless")) == "lossless");
    for (const char* bad : {"", "zfp", "zfp:rate=", "zfp:rate=0", "zfp:rate=65", "zfp:rate=8x", "zfp:accuracy=0", "zfp:accuracy=inf",
                            "zfp:precision=16", "LOSSLESS", "zstd"}) {
        BOOST_CHECK_THROW(parse_codec(bad), usage_error);
    }
}

BOOST_AUTO_TEST_CASE(lossless_round_trips_every_voxel_type_bit_for_bit) {
    for (scalar_type t : {scalar_type::u8, scalar_type::u16, scalar_type::f32}) {
        const auto v = field_of(t);
        const auto enc = encode_brick(lossless{}, v, t, odd_box);
        BOOST_TEST(enc.size() < v.size(), scalar_name(t));
        std::vector<std::byte> back(v.size());
        decode_brick(lossless{}, enc, t, odd_box, back);
        BOOST_TEST((back == v), scalar_name(t));
    }
}

BOOST_AUTO_TEST_CASE(zfp_accuracy_keeps_every_value_within_its_tolerance) {
    for (double tol : {1e-1, 1e-3, 1e-6}) {
        const auto v = field_of(scalar_type::f32);
        const auto enc = encode_brick(zfp_accuracy{tol}, v, scalar_type::f32, odd_box);
        std::vector<std::byte> back(v.size());
        decode_brick(zfp_accuracy{tol}, enc, scalar_type::f32, odd_box, back);
        const std::size_t n = v.size() / 4;
        std::vector<float> a(n), b(n);
        std::memcpy(a.data(), v.data(), v.size());
        std::memcpy(b.data(), back.data(), back.size());
        double worst = 0;
        for (std::size_t i = 0; i < n; ++i) worst = std::max(worst, std::abs(static_cast<double>(a[i]) - b[i]));
        BOOST_TEST(worst <= tol, "tolerance " << tol << ": largest error " << worst);
    }
}

BOOST_AUTO_TEST_CASE(zfp_rate_gives_every_brick_the_size_its_box_says) {
    for (double rate : {1.0, 2.5, 8.0, 16.0}) {
        for (scalar_type t : {scalar_type::f32, scalar_type::f64}) {
            std::vector<std::byte> v(static_cast<std::size_t>(odd_box.count()) * scalar_size(t));
            const auto f = field_of(scalar_type::f32);
            for (std::size_t i = 0; i < v.size() / scalar_size(t); ++i) {  // the same field in either type
                float x;
                std::memcpy(&x, f.data() + 4 * i, 4);
                if (t == scalar_type::f64) {
                    const double y = x;
                    std::memcpy(v.data() + 8 * i, &y, 8);
                } else {
                    std::memcpy(v.data() + 4 * i, &x, 4);
                }
            }
            const auto enc = encode_brick(zfp_rate{rate}, v, t, odd_box);
            BOOST_TEST(enc.size() == zfp_rate_bytes(rate, t, odd_box), "rate " << rate << " " << scalar_name(t));
            // 4 x 3 x 2 blocks of 64 values at `rate` bits each (a multiple of 64 bits at these
            // rates, so whole words of zfp's bit stream in any build).
            BOOST_TEST(zfp_rate_bytes(rate, t, odd_box) == static_cast<std::uint64_t>(std::ceil(24 * 64 * rate / 64)) * 8,
                       "rate " << rate);
            std::vector<std::byte> back(v.size());
            decode_brick(zfp_rate{rate}, enc, t, odd_box, back);
            // One byte short is refused (the fixed rate fixes the size).
            BOOST_CHECK_THROW(decode_brick(zfp_rate{rate}, std::span(enc).first(enc.size() - 1), t, odd_box, back), error);
        }
    }
}

BOOST_AUTO_TEST_CASE(zfp_refuses_integer_voxels_and_names_the_way_out) {
    try {
        check_codec_fits(zfp_rate{8}, scalar_type::u16);
        BOOST_FAIL("expected an error");
    } catch (const error& e) {
        BOOST_TEST(std::string(e.what()) ==
                   "--compress zfp:rate=8: zfp compresses float and double voxels, and these are uint16; use --compress lossless");
    }
    BOOST_CHECK_NO_THROW(check_codec_fits(lossless{}, scalar_type::u16));
    BOOST_CHECK_NO_THROW(check_codec_fits(zfp_accuracy{1e-3}, scalar_type::f64));
}

BOOST_AUTO_TEST_CASE(one_changed_byte_changes_the_checksum_and_a_bad_blosc_buffer_is_refused) {
    const auto v = field_of(scalar_type::f32);
    auto enc = encode_brick(lossless{}, v, scalar_type::f32, odd_box);
    const std::uint32_t crc = brick_checksum(enc);
    for (std::size_t at : {std::size_t{0}, enc.size() / 2, enc.size() - 1}) {
        auto bad = enc;
        bad[at] ^= std::byte{0x01};
        BOOST_TEST(brick_checksum(bad) != crc, "byte " << at);
    }
    std::vector<std::byte> back(v.size());
    BOOST_CHECK_THROW(decode_brick(lossless{}, std::span(enc).first(8), scalar_type::f32, odd_box, back), error);
    BOOST_CHECK_THROW(decode_brick(lossless{}, std::span(enc).first(enc.size() - 3), scalar_type::f32, odd_box, back), error);
}
