// The per-step min/max cache: a second scan of the same files reads nothing, a file that changed
// (rewritten, touched, replaced by another with the same size and mtime) is scanned again, and an
// entry is never trusted for another file or when it does not parse.
#include <boost/test/unit_test.hpp>

#include <fcntl.h>
#include <sys/stat.h>

#include <chrono>
#include <fstream>
#include <thread>

#include "common/write_file.hpp"
#include "fixture.hpp"
#include "pipeline/range.hpp"
#include "pipeline/range_cache.hpp"
#include "volume/nrrd.hpp"

using namespace tvvr;
using namespace tvvr::testing;
namespace fs = std::filesystem;
namespace utf = boost::unit_test;

namespace {

// Step `s` of a 4-step 8^3 float series in [0, top + s].
void write_step(const fs::path& dir, int s, float top) {
    std::vector<float> v(512);
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = (top + static_cast<float>(s)) * static_cast<float>(i) / 511.0f;
    write_nrrd(dir / ("step_" + std::to_string(s) + ".nrrd"), {8, 8, 8}, scalar_type::f32, std::as_bytes(std::span(v)));
}

series four_steps(const fs::path& dir, float top = 1.0f) {
    fs::create_directories(dir);
    for (int s = 0; s < 4; ++s) write_step(dir, s, top);
    return open_series({dir.string()});
}

// A key exists once the files are older than the file system's clock can tell apart from a
// rewrite (step_cache_key): waited for, not assumed, so that the tests below test the cache and
// not a clock tick.
void wait_until_cacheable(const series& s) {
    for (int i = 0; i < s.size(); ++i)
        for (int tries = 0; !pipeline::step_cache_key(s, i); ++tries) {
            BOOST_TEST_REQUIRE(tries < 1000, "step " << i << " never became old enough to cache");
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
        }
}

pipeline::resolved_range resolve(const series& s, const fs::path& cache) {
    pipeline::range_request rq;
    rq.cache_dir = cache;
    return pipeline::resolve_range(s, rq);
}

}  // namespace

BOOST_AUTO_TEST_CASE(a_second_scan_of_the_same_files_takes_every_steps_range_from_the_cache, *utf::timeout(60)) {
    temp_dir dir;
    const series s = four_steps(dir.path() / "in");
    wait_until_cacheable(s);
    const auto first = resolve(s, dir.path() / "cache");
    BOOST_TEST(first.scanned.size() == 4u);
    BOOST_TEST(first.cached.empty());
    BOOST_TEST(first.range.hi == 4.0);  // step 3 reaches 1 + 3
    const auto second = resolve(s, dir.path() / "cache");
    BOOST_TEST(second.cached == (std::vector<int>{0, 1, 2, 3}));
    BOOST_TEST(second.range.lo == first.range.lo);
    BOOST_TEST(second.range.hi == first.range.hi);
    // Per step too, bit for bit.
    pipeline::range_request rq;
    rq.cache_dir = dir.path() / "cache";
    rq.mode = pipeline::range_mode::per_step;
    const auto per = pipeline::resolve_range(s, rq);
    BOOST_TEST(per.cached.size() == 4u);
    for (int i = 0; i < 4; ++i) BOOST_TEST(per.steps[static_cast<std::size_t>(i)].hi == 1.0 + i, "step " << i);
}

BOOST_AUTO_TEST_CASE(what_the_cache_holds_is_what_the_run_uses_no_step_is_read, *utf::timeout(60)) {
    temp_dir dir;
    const series s = four_steps(dir.path() / "in");
    wait_until_cacheable(s);
    const fs::path cache = dir.path() / "cache";
    // An entry planted for step 2 under its exact key: the scan takes it instead of reading.
    const auto key = pipeline::step_cache_key(s, 2);
    BOOST_TEST_REQUIRE(key.has_value());
    BOOST_TEST_REQUIRE(pipeline::store_step_range(cache, *key, {-5.0, 42.0}));
    const auto r = resolve(s, cache);
    BOOST_TEST(r.cached == (std::vector<int>{2}));
    BOOST_TEST(r.range.lo == -5.0);
    BOOST_TEST(r.range.hi == 42.0);
}

BOOST_AUTO_TEST_CASE(a_step_rewritten_touched_or_replaced_is_scanned_again, *utf::timeout(60)) {
    temp_dir dir;
    const fs::path in = dir.path() / "in", cache = dir.path() / "cache";
    series s = four_steps(in);
    wait_until_cacheable(s);
    BOOST_TEST_REQUIRE(resolve(s, cache).cached.empty());
    BOOST_TEST_REQUIRE(resolve(s, cache).cached.size() == 4u);

    // Rewritten in place with the same size: new values, new mtime.
    write_step(in, 3, 9.0f);  // step 3 now reaches 12
    s = open_series({in.string()});
    wait_until_cacheable(s);
    auto r = resolve(s, cache);
    BOOST_TEST(r.cached == (std::vector<int>{0, 1, 2}));
    BOOST_TEST(r.range.hi == 12.0);

    // Touched: the same bytes, another mtime; scanned again (and the same range found).
    const fs::path step1 = in / "step_1.nrrd";
    const timespec later[2] = {{0, UTIME_NOW}, {0, UTIME_NOW}};
    BOOST_TEST_REQUIRE(::utimensat(AT_FDCWD, step1.c_str(), later, 0) == 0);
    wait_until_cacheable(s);
    r = resolve(s, cache);
    BOOST_TEST(r.cached == (std::vector<int>{0, 2, 3}));

    // Replaced by another file of the same size with the same mtime (cp -p, rsync -t): another
    // inode and ctime, so the entry of the file it replaced is not its own.
    struct stat old {};
    const fs::path step0 = in / "step_0.nrrd";
    BOOST_TEST_REQUIRE(::stat(step0.c_str(), &old) == 0);
    write_step(dir.path(), 0, 20.0f);  // step 0 of a series reaching 20
    const fs::path other = dir.path() / "step_0.nrrd";
    const timespec same[2] = {old.st_atim, old.st_mtim};
    BOOST_TEST_REQUIRE(::utimensat(AT_FDCWD, other.c_str(), same, 0) == 0);
    fs::rename(other, step0);
    struct stat now {};
    BOOST_TEST_REQUIRE(::stat(step0.c_str(), &now) == 0);
    BOOST_TEST_REQUIRE(now.st_size == old.st_size);
    BOOST_TEST_REQUIRE(now.st_mtim.tv_nsec == old.st_mtim.tv_nsec);
    wait_until_cacheable(s);
    r = resolve(s, cache);
    BOOST_TEST(r.cached == (std::vector<int>{1, 2, 3}));
    BOOST_TEST(r.range.hi == 20.0);
}

BOOST_AUTO_TEST_CASE(an_entry_is_never_trusted_for_another_file_or_when_it_does_not_parse, *utf::timeout(60)) {
    temp_dir dir;
    const fs::path cache = dir.path() / "cache";
    const series a = four_steps(dir.path() / "a");
    const series b = four_steps(dir.path() / "b");  // the same bytes, other files
    wait_until_cacheable(a);
    wait_until_cacheable(b);
    BOOST_TEST_REQUIRE(resolve(a, cache).cached.empty());
    BOOST_TEST(resolve(b, cache).cached.empty());  // a's entries are not b's

    // Step 0 of b's entry copied over step 1's file name (a colliding name): its key is not
    // step 1's, so it is ignored.
    const auto k0 = pipeline::step_cache_key(b, 0), k1 = pipeline::step_cache_key(b, 1);
    BOOST_TEST_REQUIRE((k0 && k1));
    fs::copy_file(pipeline::range_cache_file(cache, *k0), pipeline::range_cache_file(cache, *k1),
                  fs::copy_options::overwrite_existing);
    BOOST_TEST(!pipeline::load_step_range(cache, *k1).has_value());

    // Corrupt, truncated, non-finite, reversed, or with text after the range: ignored.
    const fs::path f2 = pipeline::range_cache_file(cache, *pipeline::step_cache_key(b, 2));
    const std::string k2 = *pipeline::step_cache_key(b, 2);
    for (const std::string& bad : {std::string("garbage"), k2, k2 + "\nrange 0", k2 + "\nrange 0 nan\n",
                                   k2 + "\nrange 5 1\n", k2 + "\nrange 0 1 2\n", k2 + "\nrange 0 1", k2 + "\nrange 0x0 1\n"}) {
        replace_file(f2, bad);
        BOOST_TEST(!pipeline::load_step_range(cache, k2).has_value(), bad);
    }
    replace_file(f2, k2 + "\nrange 0 3\n");  // the well-formed entry: trusted
    BOOST_TEST(pipeline::load_step_range(cache, k2)->hi == 3.0);
    // A corrupt entry costs a scan, which writes it again.
    replace_file(f2, "garbage");
    const auto r = resolve(b, cache);
    BOOST_TEST(r.cached == (std::vector<int>{0, 3}));  // 1 (the copied entry) and 2 were scanned
    BOOST_TEST(r.range.hi == 4.0);
    BOOST_TEST(resolve(b, cache).cached.size() == 4u);
}
