// Series discovery: natural order, detached data files, mismatches, empty inputs, value range.
#include <boost/test/unit_test.hpp>

#include <sys/stat.h>

#include <cmath>
#include <filesystem>
#include <span>
#include <string>

#include "common/error.hpp"
#include "common/memory.hpp"
#include "support/temp_dir.hpp"
#include "volume/nrrd.hpp"
#include "volume/series.hpp"
#include "volume/synth.hpp"

using namespace tvvr;

namespace {
void write_step(const std::filesystem::path& p, dims3 d, int step, bool detached = false) {
    nrrd_write_options o;
    o.detached = detached;
    write_nrrd(p, d, scalar_type::u8, synth_step(d, scalar_type::u8, step, 12), o);
}
std::string what_of(const std::vector<std::string>& in) {
    try {
        open_series(in);
    } catch (const tvvr::error& e) {
        return e.what();
    }
    return "(no error)";
}
}  // namespace

BOOST_AUTO_TEST_SUITE(series_)

BOOST_AUTO_TEST_CASE(natural_order_puts_step_2_before_step_10) {
    BOOST_TEST(natural_less("step_2.nrrd", "step_10.nrrd"));
    BOOST_TEST(!natural_less("step_10.nrrd", "step_2.nrrd"));
    BOOST_TEST(natural_less("a_002", "a_10"));
    BOOST_TEST(natural_less("a", "a1"));
    test::temp_dir dir;
    const dims3 d{4, 4, 4};
    for (int i : {10, 2, 1, 11, 0}) write_step(dir / ("step_" + std::to_string(i) + ".nrrd"), d, i);
    const series s = open_series({dir.path().string()});
    BOOST_REQUIRE(s.size() == 5);
    const char* expect[] = {"step_0.nrrd", "step_1.nrrd", "step_2.nrrd", "step_10.nrrd", "step_11.nrrd"};
    for (int i = 0; i < 5; ++i) BOOST_TEST(s.steps[static_cast<std::size_t>(i)].source.filename() == expect[i]);
    // a glob and a list of files give the same order
    const series g = open_series({(dir.path() / "step_*.nrrd").string()});
    BOOST_TEST(g.steps[3].source.filename() == "step_10.nrrd");
    const series l = open_series({(dir / "step_11.nrrd").string(), (dir / "step_2.nrrd").string()});
    BOOST_TEST(l.steps[0].source.filename() == "step_2.nrrd");
}

BOOST_AUTO_TEST_CASE(data_files_named_by_detached_headers_are_not_steps) {
    test::temp_dir dir;
    const dims3 d{4, 4, 4};
    for (int i = 0; i < 3; ++i) write_step(dir / ("t" + std::to_string(i) + ".nhdr"), d, i, true);
    const series s = open_series({dir.path().string()});
    BOOST_TEST(s.size() == 3);
    BOOST_TEST(s.steps[1].data.filename() == "t1.raw");
    BOOST_TEST((read_step(s, 2) == synth_step(d, scalar_type::u8, 2, 12)));
}

BOOST_AUTO_TEST_CASE(a_raw_file_that_a_bov_header_names_is_that_headers_step_not_one_of_its_own) {
    // Without the rule the directory was two steps, or refused: "v.raw" gives no sizes by name.
    test::temp_dir dir;
    const dims3 d{4, 4, 4};
    const auto voxels = synth_step(d, scalar_type::u8, 1, 12);
    dir.write("v.raw", std::string(reinterpret_cast<const char*>(voxels.data()), voxels.size()));
    dir.write("v.bov", "DATA_FILE: v.raw\nDATA_SIZE: 4 4 4\nDATA_FORMAT: BYTE\nVARIABLE: v\n");
    const series s = open_series({dir.path().string()});
    BOOST_REQUIRE(s.size() == 1);
    BOOST_TEST(s.steps[0].source.filename() == "v.bov");
    BOOST_TEST((read_step(s, 0) == voxels));
}

BOOST_AUTO_TEST_CASE(the_first_step_that_disagrees_in_sizes_is_named) {
    test::temp_dir dir;
    write_step(dir / "s1.nrrd", {4, 4, 4}, 0);
    write_step(dir / "s2.nrrd", {4, 4, 4}, 1);
    write_step(dir / "s3.nrrd", {4, 5, 4}, 2);
    write_step(dir / "s4.nrrd", {4, 6, 4}, 3);
    const auto e = what_of({dir.path().string()});
    BOOST_TEST(e.find("step 2 (") != std::string::npos, e);
    BOOST_TEST(e.find("s3.nrrd) is 4x5x4 uint8") != std::string::npos, e);
    BOOST_TEST(e.find("s1.nrrd) is 4x4x4") != std::string::npos, e);
}

BOOST_AUTO_TEST_CASE(an_empty_directory_is_an_error_naming_it) {
    test::temp_dir dir;
    const auto e = what_of({dir.path().string()});
    BOOST_TEST(e.find(dir.path().string() + ": no volume files") != std::string::npos, e);
    BOOST_TEST(what_of({(dir / "nothing_*.nrrd").string()}).find("no volume files") != std::string::npos);
    BOOST_TEST(what_of({(dir / "missing.nrrd").string()}).find("no such file") != std::string::npos);
}

// (Which range a run uses, and the scan of every step, are pipeline/range's: tests/pipeline/test_range.cpp.)
BOOST_AUTO_TEST_CASE(header_range_is_the_union_of_the_headers_min_max_only_when_every_step_has_one) {
    test::temp_dir dir;
    const dims3 d{8, 8, 8};
    for (int i = 0; i < 3; ++i) write_step(dir / ("s" + std::to_string(i) + ".nrrd"), d, i);
    BOOST_TEST(!open_series({dir.path().string()}).header_range.has_value());

    test::temp_dir synth;
    write_synth_series(synth.path(), d, scalar_type::f32, 3);
    const series h = open_series({synth.path().string()});
    BOOST_TEST_REQUIRE(h.header_range.has_value());
    value_range u{1e9, -1e9};
    for (const auto& f : h.steps) {
        BOOST_TEST_REQUIRE(f.header_range.has_value());
        u.lo = std::min(u.lo, f.header_range->lo);
        u.hi = std::max(u.hi, f.header_range->hi);
    }
    BOOST_TEST(h.header_range->lo == u.lo);
    BOOST_TEST(h.header_range->hi == u.hi);
}

BOOST_AUTO_TEST_CASE(scan_range_is_the_smallest_and_largest_finite_voxel) {
    const std::vector<float> v{3.0f, -2.5f, NAN, INFINITY, 7.25f, -INFINITY, 0.0f};
    const auto r = scan_range(std::as_bytes(std::span(v)), scalar_type::f32);
    BOOST_TEST(r.lo == -2.5);
    BOOST_TEST(r.hi == 7.25);
    const std::vector<std::int16_t> w{5, -300, 42};
    const auto q = scan_range(std::as_bytes(std::span(w)), scalar_type::i16);
    BOOST_TEST(q.lo == -300.0);
    BOOST_TEST(q.hi == 42.0);
}

// Found by the bad-input corpus (tests/app): each of these hung, or was taken silently.
BOOST_AUTO_TEST_CASE(a_fifo_as_a_step_is_refused_without_opening_it) {
    test::temp_dir dir;
    BOOST_TEST_REQUIRE(mkfifo((dir / "step_1.nrrd").c_str(), 0644) == 0);
    // Opening a FIFO for reading blocks until a writer comes: the check must come first.
    BOOST_TEST(what_of({(dir / "step_1.nrrd").string()}).find("step_1.nrrd: is not a regular file") != std::string::npos);
    BOOST_TEST(what_of({dir.path().string()}).find("step_1.nrrd: is not a regular file") != std::string::npos);
}

BOOST_AUTO_TEST_CASE(a_directory_named_like_a_step_is_refused_not_skipped) {
    test::temp_dir dir;
    write_step(dir / "step_1.nrrd", {4, 4, 4}, 1);
    std::filesystem::create_directory(dir / "step_2.nrrd");
    BOOST_TEST(what_of({dir.path().string()}).find("step_2.nrrd: is a directory, expected a volume file") != std::string::npos);
}

BOOST_AUTO_TEST_CASE(a_data_file_longer_than_its_header_says_is_refused) {
    test::temp_dir dir;
    const std::string h = "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 4 4\nencoding: raw\n";
    dir.write("long.nhdr", h + "data file: long.bin\n");
    dir.write("long.bin", std::string(64 + 10, 'x'));
    BOOST_TEST(what_of({(dir / "long.nhdr").string()}).find("long.bin: has 74 bytes, 10 more than the 64 bytes of voxels") !=
               std::string::npos);
    // byte skip -1 reads the last bytes: there a longer file is the point.
    dir.write("tail.nhdr", h + "data file: long.bin\nbyte skip: -1\n");
    BOOST_TEST(open_series({(dir / "tail.nhdr").string()}).steps[0].offset == 10u);
    dir.write("vol_4x4x4_uint8.raw", std::string(65, 'x'));
    BOOST_TEST(what_of({(dir / "vol_4x4x4_uint8.raw").string()}).find("has 65 bytes, a 4x4x4 uint8 volume needs 64") != std::string::npos);
}

BOOST_AUTO_TEST_CASE(a_step_larger_than_the_machine_memory_is_refused_before_any_read) {
    test::temp_dir dir;
    // 60 GiB of voxels, under the header limit; the data file is sparse.
    const std::uint64_t bytes = std::uint64_t{4096} * 4096 * 3840;
    if (bytes <= usable_memory_bytes()) return;  // a machine this large needs the pipeline's check (tests/app)
    dir.write("huge.nhdr", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4096 4096 3840\nencoding: raw\ndata file: huge.raw\n");
    std::filesystem::resize_file(dir.write("huge.raw", ""), bytes);
    BOOST_TEST(what_of({(dir / "huge.nhdr").string()}).find("step needs 64424509440 bytes, more than this machine's") != std::string::npos);
}

BOOST_AUTO_TEST_SUITE_END()
