// The calibration cache: found and used for the same key, refused (with a warning naming the
// file) when stale, foreign or corrupt, and readable by tvvr model as a calibration CSV.
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <fstream>

#include "model/calibration_cache.hpp"
#include "support/temp_dir.hpp"

using namespace tvvr::model;
namespace tt = boost::test_tools;

namespace {

cache_key key_of(int P) {
    return {{"machine", "testhost/Some CPU/2 cores"}, {"P", std::to_string(P)}, {"dims", "128x128x128"},
            {"type", "f32"}, {"image", "256x256"}, {"step", "1"}, {"shading", "on"},
            {"distribution", "bricks"}, {"io", "uring 406.6 MB/s"}};
}

cached_calibration entry(std::int64_t written) {
    cached_calibration e;
    e.cal.set(1, {0.02, 0.05, 0.019});
    e.cal.set(2, {0.022, 0.04, 0.018});
    e.setup_s = 0.004;
    e.cold_s = {{1, 0.01}, {2, 0.02}};
    e.written = written;
    return e;
}

constexpr std::int64_t day = 86400;

}  // namespace

BOOST_AUTO_TEST_CASE(a_stored_calibration_is_found_and_used_for_the_same_key) {
    tvvr::test::temp_dir dir;
    store_cached(dir.path(), key_of(2), entry(1000 * day));
    const auto got = load_cached(dir.path(), key_of(2), 1000 * day + 60, 7 * day);
    BOOST_TEST(static_cast<int>(got.status) == static_cast<int>(cache_status::used));
    BOOST_TEST(got.warning.empty());
    BOOST_TEST_REQUIRE(got.entry.has_value());
    BOOST_TEST(got.entry->cal.at(2).t_or == 0.04);  // shortest round-trip numbers: exact
    BOOST_TEST(got.entry->cal.at(1).t_read == 0.019);
    BOOST_TEST(got.entry->setup_s == 0.004);
    BOOST_TEST(got.entry->cold_s.at(2) == 0.02);
    // The file is also a calibration CSV for tvvr model.
    BOOST_TEST(read_calibration_csv(cache_file(dir.path(), key_of(2))).at(1).t_io == 0.02);
}

BOOST_AUTO_TEST_CASE(another_key_has_another_file_and_nothing_is_found_for_it) {
    tvvr::test::temp_dir dir;
    store_cached(dir.path(), key_of(2), entry(1000 * day));
    BOOST_TEST(cache_file(dir.path(), key_of(2)) != cache_file(dir.path(), key_of(4)));
    const auto got = load_cached(dir.path(), key_of(4), 1000 * day, 7 * day);
    BOOST_TEST(static_cast<int>(got.status) == static_cast<int>(cache_status::missing));
    BOOST_TEST(got.warning.empty());
}

BOOST_AUTO_TEST_CASE(a_stale_calibration_is_refused) {
    tvvr::test::temp_dir dir;
    store_cached(dir.path(), key_of(2), entry(1000 * day));
    const auto got = load_cached(dir.path(), key_of(2), 1008 * day, 7 * day);
    BOOST_TEST(static_cast<int>(got.status) == static_cast<int>(cache_status::stale));
    BOOST_TEST(!got.entry.has_value());
    BOOST_TEST(got.warning.find("stale") != std::string::npos);
    // Written in the future (a clock set back): not trusted either.
    BOOST_TEST(static_cast<int>(load_cached(dir.path(), key_of(2), 999 * day, 7 * day).status) ==
               static_cast<int>(cache_status::stale));
}

BOOST_AUTO_TEST_CASE(a_foreign_file_under_the_keys_name_is_refused_with_a_warning_naming_it) {
    tvvr::test::temp_dir dir;
    // Another run's calibration copied to this key's file name.
    store_cached(dir.path(), key_of(4), entry(1000 * day));
    std::filesystem::rename(cache_file(dir.path(), key_of(4)), cache_file(dir.path(), key_of(2)));
    auto got = load_cached(dir.path(), key_of(2), 1000 * day, 7 * day);
    BOOST_TEST(static_cast<int>(got.status) == static_cast<int>(cache_status::foreign));
    BOOST_TEST(got.warning.find(cache_file(dir.path(), key_of(2)).string()) != std::string::npos);
    // A person's calibration CSV (no cache lines) put there.
    {
        std::ofstream out(cache_file(dir.path(), key_of(2)));
        out << "group_size,t_io,t_or\n1,0.1,0.2\n";
    }
    got = load_cached(dir.path(), key_of(2), 1000 * day, 7 * day);
    BOOST_TEST(static_cast<int>(got.status) == static_cast<int>(cache_status::foreign));
}

BOOST_AUTO_TEST_CASE(a_corrupt_file_is_refused_not_trusted) {
    tvvr::test::temp_dir dir;
    const auto file = cache_file(dir.path(), key_of(2));
    for (const std::string& text : {std::string("garbage\n"), std::string("group_size,t_io,t_or,t_read\n1,0.5,0.2,0.1\n"),
                                   std::string("group_size,t_io,t_or,t_read\n1,0.1,0.2,0.1\n# tvvr calibration cache v1\n"
                                               "# cold_s 7 0.1\n")}) {
        {
            std::ofstream out(file);
            out << text;
        }
        const auto got = load_cached(dir.path(), key_of(2), 1000 * day, 7 * day);
        BOOST_TEST_CONTEXT(text) {
            BOOST_TEST(static_cast<int>(got.status) == static_cast<int>(cache_status::corrupt));
            BOOST_TEST(!got.entry.has_value());
            BOOST_TEST(got.warning.find(file.string()) != std::string::npos);
        }
    }
}

BOOST_AUTO_TEST_CASE(a_refresh_replaces_the_group_sizes_a_run_measured_and_keeps_the_rest) {
    cached_calibration fresh;
    fresh.cal.set(2, {0.03, 0.06, 0.025});
    fresh.cold_s = {{2, 0.05}};
    fresh.written = 2000 * day;
    const auto r = refreshed(entry(1000 * day), fresh);
    BOOST_TEST(r.cal.at(2).t_or == 0.06);
    BOOST_TEST(r.cal.at(1).t_or == 0.05);
    BOOST_TEST(r.cold_s.at(2) == 0.05);
    BOOST_TEST(r.written == 2000 * day);
}

BOOST_AUTO_TEST_CASE(the_cache_lives_under_xdg_cache_home) {
    ::setenv("XDG_CACHE_HOME", "/some/where", 1);
    BOOST_TEST(cache_dir() == std::filesystem::path("/some/where/tvvr"));
    BOOST_TEST(!machine_id().empty());
}
