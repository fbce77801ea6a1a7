// gzip data decoded as gzip -d decodes them: CRC32 and length checked, members concatenated,
// nothing past the voxels or past the last member accepted. The streams are made here with
// zlib's own compressor, so every expected byte is known.
#include <boost/test/unit_test.hpp>

#include <zlib.h>

#include <cstddef>
#include <string>
#include <vector>

#include "common/error.hpp"
#include "volume/nrrd.hpp"

using namespace tvvr;

namespace {

std::vector<std::byte> pattern(std::size_t n) {
    std::vector<std::byte> v(n);
    for (std::size_t i = 0; i < n; ++i) v[i] = static_cast<std::byte>((i * 7 + i / 13) & 0xff);
    return v;
}

// One gzip member holding `data` (windowBits 15+16: the gzip wrapper, with CRC32 and ISIZE).
std::vector<std::byte> gzip_member(const std::vector<std::byte>& data) {
    z_stream z{};
    BOOST_TEST_REQUIRE(deflateInit2(&z, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) == Z_OK);
    std::vector<std::byte> out(deflateBound(&z, static_cast<uLong>(data.size())) + 64);
    z.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(data.data()));
    z.avail_in = static_cast<uInt>(data.size());
    z.next_out = reinterpret_cast<Bytef*>(out.data());
    z.avail_out = static_cast<uInt>(out.size());
    BOOST_TEST_REQUIRE(deflate(&z, Z_FINISH) == Z_STREAM_END);
    out.resize(z.total_out);
    deflateEnd(&z);
    return out;
}

std::string error_of(const std::vector<std::byte>& in, std::size_t want, std::uint64_t skip = 0) {
    std::vector<std::byte> out(want);
    try {
        gunzip_into(in, skip, out, "d.raw.gz");
    } catch (const tvvr::error& e) {
        return e.what();
    }
    return "(no error)";
}

void append(std::vector<std::byte>& a, const std::vector<std::byte>& b) { a.insert(a.end(), b.begin(), b.end()); }

}  // namespace

BOOST_AUTO_TEST_SUITE(gzip)

BOOST_AUTO_TEST_CASE(a_flipped_crc32_is_refused_naming_the_check) {
    const auto v = pattern(4096);
    auto g = gzip_member(v);
    g[g.size() - 8] ^= std::byte{1};  // the first byte of the CRC32
    const auto e = error_of(g, v.size());
    BOOST_TEST(e.find("d.raw.gz: gzip data are corrupt (incorrect data check)") != std::string::npos, e);
}

BOOST_AUTO_TEST_CASE(a_flipped_length_is_refused_naming_the_check) {
    const auto v = pattern(4096);
    auto g = gzip_member(v);
    g[g.size() - 4] ^= std::byte{1};  // ISIZE
    const auto e = error_of(g, v.size());
    BOOST_TEST(e.find("gzip data are corrupt (incorrect length check)") != std::string::npos, e);
}

BOOST_AUTO_TEST_CASE(a_flipped_payload_byte_that_still_inflates_is_caught_by_the_crc) {
    // Find a flip that deflate accepts (it inflates to the right length with other bytes): only the
    // CRC can catch it, which the old decoder never read.
    const auto v = pattern(4096);
    const auto g = gzip_member(v);
    int caught = 0;
    for (std::size_t i = 10; i + 8 < g.size() && caught < 3; ++i) {
        auto c = g;
        c[i] ^= std::byte{0x10};
        std::vector<std::byte> out(v.size());
        try {
            gunzip_into(c, 0, out, "d.raw.gz");
            BOOST_TEST((out == v), "a flip at byte " << i << " was accepted with other voxels");
        } catch (const tvvr::error&) {
            ++caught;
        }
    }
    BOOST_TEST(caught == 3);
}

BOOST_AUTO_TEST_CASE(members_that_follow_one_another_decode_as_one_stream) {
    // cat a.gz b.gz, pigz and bgzip write several members; gzip -d concatenates them.
    const auto v = pattern(10000);
    std::vector<std::byte> g;
    append(g, gzip_member({v.begin(), v.begin() + 1000}));
    append(g, gzip_member({v.begin() + 1000, v.begin() + 1000}));  // an empty member, as bgzip ends with
    append(g, gzip_member({v.begin() + 1000, v.begin() + 7777}));
    append(g, gzip_member({v.begin() + 7777, v.end()}));
    std::vector<std::byte> out(v.size());
    gunzip_into(g, 0, out, "d.raw.gz");
    BOOST_TEST((out == v));
    // with a byte skip that ends inside the second data member
    std::vector<std::byte> tail(v.size() - 5000);
    gunzip_into(g, 5000, tail, "d.raw.gz");
    BOOST_TEST((tail == std::vector<std::byte>(v.begin() + 5000, v.end())));
}

BOOST_AUTO_TEST_CASE(a_stream_that_inflates_to_more_than_the_sizes_say_is_refused) {
    const auto v = pattern(600);
    const auto e = error_of(gzip_member(v), 512);
    BOOST_TEST(e.find("d.raw.gz: gzip data inflate to more than the 512 bytes of voxels") != std::string::npos, e);
    // the excess in a second member is as wrong
    std::vector<std::byte> g = gzip_member({v.begin(), v.begin() + 512});
    append(g, gzip_member({v.begin(), v.begin() + 1}));
    BOOST_TEST(error_of(g, 512).find("inflate to more than") != std::string::npos);
}

BOOST_AUTO_TEST_CASE(bytes_after_the_last_member_and_a_missing_trailer_are_refused) {
    const auto v = pattern(512);
    auto g = gzip_member(v);
    auto junk = g;
    for (char c : std::string("garbage!")) junk.push_back(static_cast<std::byte>(c));
    const auto e = error_of(junk, 512);
    BOOST_TEST(e.find("d.raw.gz: 8 bytes after the end of the gzip data (member 1)") != std::string::npos, e);
    g.resize(g.size() - 8);
    const auto t = error_of(g, 512);
    BOOST_TEST(t.find("gzip data end before the trailer of member 1") != std::string::npos, t);
}

BOOST_AUTO_TEST_CASE(a_short_stream_still_says_how_much_it_held) {
    const auto v = pattern(300);
    const auto e = error_of(gzip_member(v), 512);
    BOOST_TEST(e.find("gzip data end early: got 300 of 512 bytes") != std::string::npos, e);
}

BOOST_AUTO_TEST_SUITE_END()
