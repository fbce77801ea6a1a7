// The direct distribution path end to end: a bricked store's bricks, read as one read each
// through read-ahead with O_DIRECT, equal the matching regions of the original volume.
#include <boost/test/unit_test.hpp>

#include <asio/awaitable.hpp>

#include "helpers.hpp"
#include "io/read_ahead.hpp"
#include "support/temp_dir.hpp"
#include "volume/bricked.hpp"
#include "volume/series.hpp"
#include "volume/synth.hpp"

using namespace tvvr;

BOOST_AUTO_TEST_SUITE(bricked_read)

BOOST_AUTO_TEST_CASE(bricks_read_through_read_ahead_equal_their_regions_of_the_original) {
    test::temp_dir src, dst;
    const dims3 d{31, 20, 17};
    write_synth_series(src.path(), d, scalar_type::u16, 4);
    const series in = open_series({src.path().string()});
    convert_to_bricked(in, dst.path(), 5, {0, 65535});
    const series s = open_series({dst.path().string()});
    BOOST_REQUIRE(s.bricked.has_value());
    std::vector<io::step_spec> steps;
    for (const auto& st : s.steps) {
        io::step_spec spec;
        for (const auto& b : s.bricked->bricks) spec.pieces.push_back({st.data, b.offset, b.length});
        steps.push_back(spec);
    }
    for (bool direct : {false, true}) {
        asio::io_context ctx(1);
        io::io_options o;
        o.direct = direct;
        io::io_manager io(ctx, o);
        io::read_ahead ra(io, steps, {2, 0});
        test::run_coroutine(ctx, [&]() -> asio::awaitable<void> {
            for (int step = 0; step < s.size(); ++step) {
                io::step_data data = co_await ra.next();
                const auto whole = read_step(in, step);
                for (std::size_t b = 0; b < data.pieces.size(); ++b) {
                    const auto expect = extract_box(whole, d, s.type, s.bricked->bricks[b].box);
                    const auto got = data.pieces[b].span();
                    BOOST_TEST_INFO((direct ? "direct" : "buffered") << " step " << step << " brick " << b);
                    BOOST_TEST(std::equal(got.begin(), got.end(), expect.begin(), expect.end()));
                    ra.give_back(std::move(data.pieces[b]));
                }
            }
        });
    }
}

BOOST_AUTO_TEST_SUITE_END()
