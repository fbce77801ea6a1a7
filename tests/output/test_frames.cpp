// Frame files: EXR round trip with attributes, PNG over a background, names, atomic appearance,
// temporaries that are unique and never a link.
#include <boost/test/unit_test.hpp>

#include <sys/stat.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <string>
#include <unistd.h>

#include "common/error.hpp"
#include "common/write_file.hpp"
#include "output/frame.hpp"
#include "support/failing_new.hpp"

using namespace tvvr;
using namespace tvvr::output;
namespace fs = std::filesystem;

namespace {

struct temp_dir {
    fs::path path = fs::temp_directory_path() / ("tvvr-output-" + std::to_string(::getpid()));
    temp_dir() { fs::create_directories(path); }
    ~temp_dir() { fs::remove_all(path); }
};

// A frame with a smooth ramp of valid premultiplied colours and fully clear corners.
tvvr::image test_frame(int w, int h) {
    tvvr::image im(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            float* p = &im.rgba[4 * (static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x))];
            const float a = static_cast<float>(x) / static_cast<float>(w - 1);
            p[3] = a;
            p[0] = a * static_cast<float>(y) / static_cast<float>(h - 1);
            p[1] = a * 0.5f;
            p[2] = a * 0.123456f;
        }
    return im;
}

std::size_t files_in(const fs::path& d) {
    std::size_t n = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator(d)) ++n;
    return n;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(frames)

BOOST_AUTO_TEST_CASE(an_exr_read_back_equals_the_frame_within_half_precision_and_keeps_its_attributes) {
    const temp_dir dir;
    const auto frame = test_frame(37, 23);
    frame_attributes attrs;
    attrs.time_step = 12;
    attrs.frame_index = 12;
    attrs.source_file = "data/step_0012.nhdr";
    attrs.camera.azimuth_deg = 40;
    attrs.camera.distance = 1.5;
    const fs::path p = dir.path / frame_name(12, format::exr);
    write_exr(p, frame, attrs);
    BOOST_TEST(files_in(dir.path) == 1u);  // no temporary left behind
    const auto back = read_exr(p);
    BOOST_REQUIRE_EQUAL(back.image.width, 37);
    BOOST_REQUIRE_EQUAL(back.image.height, 23);
    for (std::size_t i = 0; i < frame.rgba.size(); ++i)
        // half: 11 significant bits, so relative 2^-11, plus the smallest normal near 0
        BOOST_TEST(std::abs(back.image.rgba[i] - frame.rgba[i]) <= std::abs(frame.rgba[i]) * 0.00049f + 6.2e-5f);
    BOOST_TEST(back.attributes.time_step == 12);
    BOOST_TEST(back.attributes.source_file == "data/step_0012.nhdr");
    BOOST_TEST(back.attributes.camera.azimuth_deg == 40.0);
    BOOST_TEST(back.attributes.camera.distance == 1.5);
    BOOST_TEST(is_valid_frame(p));
}

// Memory running out anywhere in an EXR frame's write: each allocation of the write made to fail
// in turn, once or for good. Each ends one of two ways: an exception (a tvvr::error naming the
// memory, or the bad_alloc itself where even the message could not be made), with no file and no
// temporary left; or the whole frame, byte for byte the frame written without a failure. OpenEXR
// 3.1 lost some of these failures and returned with scan lines left out, and such a frame was
// renamed into place (found by the app's allocation-failure sweeps, session 10); write_exr now
// reads the encoding back before it writes it.
BOOST_AUTO_TEST_CASE(an_allocation_failing_anywhere_in_an_exr_write_is_an_error_or_the_whole_frame,
                     *boost::unit_test::precondition(tvvr::testing::allocation_failures_available)) {
    const temp_dir dir;
    const auto frame = test_frame(64, 48);
    frame_attributes attrs;
    attrs.source_file = "data/step_0003.nhdr";
    const fs::path ref = dir.path / "ref.exr", p = dir.path / frame_name(3, format::exr);
    long calls = 0;
    {
        const tvvr::testing::failing_allocations count_only(0, 0);
        write_exr(ref, frame, attrs);
        calls = tvvr::testing::failing_allocations::calls();
    }
    std::ifstream rf(ref, std::ios::binary);
    const std::string reference((std::istreambuf_iterator<char>(rf)), std::istreambuf_iterator<char>());
    BOOST_TEST_REQUIRE(calls > 10);
    int failed = 0, whole = 0;
    for (long n = 0; n < calls; ++n)
        for (const long count : {1L, 1L << 40}) {
            std::error_code ignore;
            fs::remove(p, ignore);
            std::string what;
            bool threw = false;
            {
                const tvvr::testing::failing_allocations failing(n, count);
                try {
                    write_exr(p, frame, attrs);
                } catch (const tvvr::error& e) {
                    threw = true;
                    try {
                        what = e.what();
                    } catch (...) {
                    }
                } catch (const std::bad_alloc&) {
                    threw = true;
                    what = "std::bad_alloc";
                }
            }
            BOOST_TEST_CONTEXT("allocation " << n << " of " << calls << (count == 1 ? " fails" : " on fail") << ": "
                                             << (threw ? what : "written")) {
                BOOST_TEST(files_in(dir.path) == (threw ? 1u : 2u));  // ref.exr, and the frame when written; no temporary
                if (threw) {
                    ++failed;
                    BOOST_TEST((what.find("not enough memory") != std::string::npos || what == "std::bad_alloc"));
                } else {
                    ++whole;
                    std::ifstream f(p, std::ios::binary);
                    const std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
                    BOOST_TEST((bytes == reference));
                }
            }
        }
    BOOST_TEST_MESSAGE("an EXR write of 64x48: " << calls << " allocations; failed " << failed << ", whole " << whole);
    BOOST_TEST(failed > 0);
}

BOOST_AUTO_TEST_CASE(a_png_is_the_frame_over_the_background_in_8_bits) {
    const temp_dir dir;
    tvvr::image im(2, 1);
    // Pixel 0: clear, shows the background. Pixel 1: half-transparent red (premultiplied 0.5, 0, 0, 0.5).
    im.rgba = {0, 0, 0, 0, 0.5f, 0, 0, 0.5f};
    const fs::path p = dir.path / frame_name(3, format::png);
    write_png(p, im, {0.2f, 0.4f, 1.0f});
    const auto px = read_png(p);
    BOOST_REQUIRE_EQUAL(px.width, 2);
    const std::vector<unsigned char> expect{51, 102, 255, 153, 51, 128};  // round(255 * (c + (1 - a) * bg))
    BOOST_TEST(px.rgb == expect, boost::test_tools::per_element());
    BOOST_TEST(is_valid_frame(p));
}

BOOST_AUTO_TEST_CASE(frame_names_are_zero_padded_for_ffmpeg) {
    BOOST_TEST(frame_name(0, format::exr) == "frame_0000.exr");
    BOOST_TEST(frame_name(42, format::png) == "frame_0042.png");
    BOOST_TEST(frame_name(12345, format::png) == "frame_12345.png");
}

BOOST_AUTO_TEST_CASE(a_truncated_or_missing_frame_is_not_valid_and_reading_it_names_the_file) {
    const temp_dir dir;
    const fs::path p = dir.path / "frame_0000.exr";
    write_exr(p, test_frame(64, 64), {});
    const auto size = fs::file_size(p);
    fs::resize_file(p, size / 2);
    BOOST_TEST(!is_valid_frame(p));
    BOOST_CHECK_EXCEPTION(read_exr(p), tvvr::error, [&](const tvvr::error& e) { return std::string(e.what()).find(p.string()) != std::string::npos; });
    const fs::path q = dir.path / "frame_0001.png";
    write_png(q, test_frame(16, 16), {0, 0, 0});
    fs::resize_file(q, fs::file_size(q) / 2);
    BOOST_TEST(!is_valid_frame(q));
    BOOST_TEST(!is_valid_frame(dir.path / "frame_0002.exr"));
}

BOOST_AUTO_TEST_CASE(writing_into_a_missing_directory_is_a_clear_error) {
    BOOST_CHECK_EXCEPTION(write_png("/nonexistent-dir/frame_0000.png", test_frame(4, 4), {0, 0, 0}), tvvr::error,
                          [](const tvvr::error& e) { return std::string(e.what()).find("/nonexistent-dir/frame_0000.png") != std::string::npos; });
    BOOST_CHECK_THROW(write_exr("/nonexistent-dir/frame_0000.exr", test_frame(4, 4), {}), tvvr::error);
}

BOOST_AUTO_TEST_CASE(each_write_has_its_own_temporary_a_regular_file_that_the_last_net_knows_by_name) {
    const temp_dir dir;
    const fs::path p = dir.path / "frame_0000.png";
    std::vector<std::string> seen;
    for (int k = 0; k < 2; ++k)
        write_via_temporary(p, [&](int fd) {
            std::vector<std::string> names;
            for (const auto& e : fs::directory_iterator(dir.path)) names.push_back(e.path().filename().string());
            BOOST_TEST_REQUIRE(names.size() == 1u + static_cast<std::size_t>(k));  // the temporary (and the frame before it)
            for (const auto& n : names) {
                if (n == "frame_0000.png") continue;
                BOOST_TEST(is_temporary_of(n, "frame_0000.png"), n);  // what --overwrite and the frame count look for
                struct stat st {};
                BOOST_TEST_REQUIRE(::lstat((dir.path / n).c_str(), &st) == 0);
                BOOST_TEST(S_ISREG(st.st_mode));
                seen.push_back(n);
            }
            const char bytes[] = "x";
            write_parts_to(fd, {std::as_bytes(std::span(bytes, 1))}, p);
        });
    BOOST_TEST_REQUIRE(seen.size() == 2u);
    BOOST_TEST(seen[0] != seen[1]);  // no name known before its file exists
    BOOST_TEST(!is_temporary_of(".frame_0000.png.notes", "frame_0000.png"));
    BOOST_TEST(!is_temporary_of(".frame_0000.png.Ab3x?9.tmp", "frame_0000.png"));
    BOOST_TEST(is_temporary_of(".frame_0000.png.tmp", "frame_0000.png"));  // the fixed name of older versions
}

BOOST_AUTO_TEST_CASE(a_frame_written_over_a_link_replaces_the_link_and_leaves_its_target) {
    const temp_dir dir;
    const fs::path victim = dir.path / "victim", p = dir.path / "frame_0001.png";
    std::ofstream(victim.string()) << "the user's file";
    fs::create_symlink(victim, p);
    write_png(p, test_frame(8, 8), {0, 0, 0});
    BOOST_TEST(!fs::is_symlink(p));
    BOOST_TEST(is_valid_frame(p));
    std::ifstream in(victim.string());
    BOOST_TEST(std::string(std::istreambuf_iterator<char>(in), {}) == "the user's file");
}

BOOST_AUTO_TEST_SUITE_END()
