// The movie encoder, checked by decoding what it wrote with libavformat/libavcodec (through
// tests/support/movie_probe.hpp, as the pipeline's tests do): codec, pixel format, frame count,
// frame rate, the pictures themselves; odd sizes; interrupted runs.
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <filesystem>
#include <string>

#include "common/error.hpp"
#include "common/write_file.hpp"
#include "output/movie.hpp"
#include "support/movie_probe.hpp"
#include "support/temp_dir.hpp"

using namespace tvvr;
using namespace tvvr::output;

namespace {

using tvvr::test::movie_probe;
using tvvr::test::probe_movie;

// Mean luma of the first decoded picture: a picture, not a black or blank one.
double mean_first(const movie_probe& p) {
    if (p.luma.empty()) return 0;
    double sum = 0;
    for (unsigned char y : p.luma.front()) sum += y;
    return sum / static_cast<double>(p.luma.front().size());
}

rgb_image gradient(int w, int h, int k) {
    rgb_image img(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            unsigned char* p = img.at(x, y);
            p[0] = static_cast<unsigned char>((x * 255) / std::max(1, w - 1));
            p[1] = static_cast<unsigned char>((y * 255) / std::max(1, h - 1));
            p[2] = static_cast<unsigned char>((k * 40) % 256);
        }
    return img;
}

// How many temporaries of `name` (".NAME.XXXXXX.tmp") are in `dir`.
int temporaries_of(const std::filesystem::path& dir, const std::string& name) {
    int n = 0;
    for (const auto& e : std::filesystem::directory_iterator(dir)) n += is_temporary_of(e.path().filename().string(), name) ? 1 : 0;
    return n;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(movie)

BOOST_AUTO_TEST_CASE(an_mp4_decodes_as_h264_yuv420p_with_every_frame_at_the_asked_rate) {
    test::temp_dir dir;
    const auto path = dir / "out.mp4";
    {
        movie_writer m(path, 64, 48, {.fps = 12});
        for (int k = 0; k < 7; ++k) m.add(gradient(64, 48, k));
        BOOST_TEST(!std::filesystem::exists(path));  // only the temporary while it is written
        m.finish();
    }
    const movie_probe p = probe_movie(path);
    BOOST_TEST(p.codec == AV_CODEC_ID_H264);
    BOOST_TEST(p.pix_fmt == AV_PIX_FMT_YUV420P);
    BOOST_TEST(p.frames() == 7);
    BOOST_TEST(p.rate.num == 12);
    BOOST_TEST(p.rate.den == 1);
    BOOST_TEST(p.width == 64);
    BOOST_TEST(std::abs(mean_first(p) - 128) < 40);  // a picture, not a black or blank one
    BOOST_TEST(temporaries_of(dir.path(), "out.mp4") == 0);
}

BOOST_AUTO_TEST_CASE(odd_sizes_are_padded_to_even_ones_and_webm_is_vp9) {
    test::temp_dir dir;
    const auto path = dir / "odd.webm";
    {
        movie_writer m(path, 33, 17, {.fps = 24});
        for (int k = 0; k < 5; ++k) m.add(gradient(33, 17, k));
        m.finish();
    }
    const movie_probe p = probe_movie(path);
    BOOST_TEST(p.codec == AV_CODEC_ID_VP9);
    BOOST_TEST(p.pix_fmt == AV_PIX_FMT_YUV420P);
    BOOST_TEST(p.frames() == 5);
    BOOST_TEST(p.width == 34);
    BOOST_TEST(p.height == 18);
    BOOST_TEST(p.rate.num == 24);
}

BOOST_AUTO_TEST_CASE(a_writer_dropped_mid_run_leaves_a_playable_movie_of_the_frames_done_or_none) {
    test::temp_dir dir;
    {
        movie_writer m(dir / "cut.mp4", 32, 32, {});
        for (int k = 0; k < 3; ++k) m.add(gradient(32, 32, k));
        // An exception unwinding the run drops the writer here, without finish().
    }
    BOOST_TEST(probe_movie(dir / "cut.mp4").frames() == 3);
    { movie_writer m(dir / "none.mp4", 32, 32, {}); }
    BOOST_TEST(!std::filesystem::exists(dir / "none.mp4"));
    BOOST_TEST(temporaries_of(dir.path(), "none.mp4") == 0);
}

BOOST_AUTO_TEST_CASE(an_unknown_container_or_a_frame_of_another_size_is_refused) {
    test::temp_dir dir;
    BOOST_CHECK_EXCEPTION(check_movie_path(dir / "x.avi"), tvvr::error,
                          [](const tvvr::error& e) { return std::string(e.what()).find(".mp4 (H.264) or .webm (VP9)") != std::string::npos; });
    movie_writer m(dir / "y.mp4", 32, 32, {});
    BOOST_CHECK_THROW(m.add(gradient(16, 16, 0)), tvvr::error);
}

BOOST_AUTO_TEST_SUITE_END()
