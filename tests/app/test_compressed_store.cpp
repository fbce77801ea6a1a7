// Compressed bricked stores through the real binary (issue 29): zfp accuracy within its bound on
// every voxel, zfp rate 8 frames within 45 dB of the raw store's, lossless frames bit-identical
// to the raw store's, every P and partitioning equal to the single-node frame of the same store,
// a corrupt or cut brick one line naming the file and brick, bad --compress values usage errors,
// a lossy store's index ranging over its decoded values (no clipping on the host's decode).
#include <boost/test/unit_test.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "output/frame.hpp"
#include "support/files.hpp"
#include "support/spawn.hpp"
#include "support/temp_dir.hpp"
#include "app_helpers.hpp"

namespace fs = std::filesystem;
using tvvr::test::read_all;
using tvvr::test::temp_dir;
using tvvr::testing::child_result;
using tvvr::testing::run_tvvr;
using namespace tvvr::test::app;

namespace {

child_result ok(const temp_dir& d, std::vector<std::string> args, const std::string& name) {
    child_result r = tvvr::testing::run_program(tvvr::testing::tvvr_binary().string(), args, d / (name + ".err"), d / (name + ".out"));
    BOOST_TEST_REQUIRE(r.status == 0, name << ": " << r.err);
    return r;
}

void convert(const temp_dir& d, const std::string& in, const std::string& out, int bricks, const std::string& compress) {
    std::vector<std::string> a = {"convert", (d / in).string(), "-o", (d / out).string(), "--bricks", std::to_string(bricks)};
    if (!compress.empty()) a.insert(a.end(), {"--compress", compress});
    ok(d, a, "convert-" + out);
}

// Renders `store` into `out` as EXR frames (two frames of an orbit) with `extra`.
void render(const temp_dir& d, const std::string& store, const std::string& out, std::vector<std::string> extra) {
    std::vector<std::string> a = {"render", (d / store).string(), "-o", (d / out).string(), "-q", "--format", "exr",
                                  "--image", "64x56", "--annotate", "none"};
    a.insert(a.end(), extra.begin(), extra.end());
    ok(d, a, "render-" + out);
}

std::vector<std::string> frames_of(const fs::path& dir) {
    std::vector<std::string> v;
    for (const auto& e : fs::directory_iterator(dir))
        if (e.path().extension() == ".exr") v.push_back(e.path().filename().string());
    std::sort(v.begin(), v.end());
    return v;
}

// The largest difference of two frames' premultiplied RGBA, and their PSNR (peak 1).
struct frame_diff {
    float worst = 0;
    double psnr_db = 0;
    double sum = 0;  // of the first frame: something is drawn
};
frame_diff compare(const fs::path& a, const fs::path& b) {
    const auto fa = tvvr::output::read_exr(a), fb = tvvr::output::read_exr(b);
    BOOST_TEST_REQUIRE(fa.image.rgba.size() == fb.image.rgba.size());
    frame_diff r;
    double se = 0;
    for (std::size_t i = 0; i < fa.image.rgba.size(); ++i) {
        const float e = std::abs(fa.image.rgba[i] - fb.image.rgba[i]);
        r.worst = std::max(r.worst, e);
        se += static_cast<double>(e) * e;
        r.sum += fa.image.rgba[i];
    }
    const double mse = se / static_cast<double>(fa.image.rgba.size());
    r.psnr_db = mse == 0 ? INFINITY : 10 * std::log10(1.0 / mse);
    return r;
}

// The float voxels of a synth NRRD step (attached, raw, little endian: the data end the file).
std::vector<float> nrrd_floats(const fs::path& file, std::size_t count) {
    const std::string bytes = read_all(file);
    BOOST_TEST_REQUIRE(bytes.size() >= count * sizeof(float));
    std::vector<float> v(count);
    std::memcpy(v.data(), bytes.data() + bytes.size() - count * sizeof(float), count * sizeof(float));
    return v;
}

// Bytes of every step file of a store.
std::uintmax_t store_bytes(const fs::path& dir) {
    std::uintmax_t n = 0;
    for (const auto& e : fs::directory_iterator(dir))
        if (e.path().extension() == ".bricks") n += fs::file_size(e.path());
    return n;
}

const std::vector<std::string> orbit = {"--frames", "2", "--orbit", "40"};

std::vector<std::string> with(std::vector<std::string> a, const std::vector<std::string>& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
}

}  // namespace

BOOST_AUTO_TEST_CASE(a_zfp_accuracy_store_decodes_every_voxel_within_its_tolerance) {
    const temp_dir d;
    synth(d, "in", "40x36x32", "f32", 2);
    convert(d, "in", "acc", 3, "zfp:accuracy=0.001");
    // Read back through tvvr itself: a store of one brick, from the compressed store, holds the
    // decoded volume as it is (its one brick is the whole volume, at offset 0).
    convert(d, "acc", "back", 1, "");
    const std::size_t count = 40 * 36 * 32;
    for (int s = 0; s < 2; ++s) {
        const auto want = nrrd_floats(d / "in" / ("synth_00" + std::to_string(s) + ".nrrd"), count);
        const std::string got_bytes = read_all(d / "back" / ("step_000" + std::to_string(s) + ".bricks"));
        BOOST_TEST_REQUIRE(got_bytes.size() >= count * sizeof(float));
        std::vector<float> got(count);
        std::memcpy(got.data(), got_bytes.data(), count * sizeof(float));
        double worst = 0;
        bool changed = false;
        for (std::size_t i = 0; i < count; ++i) {
            worst = std::max(worst, std::abs(static_cast<double>(got[i]) - want[i]));
            changed |= got[i] != want[i];
        }
        BOOST_TEST(worst <= 0.001, "step " << s << ": largest error " << worst);
        BOOST_TEST(changed, "step " << s << ": lossy, so some voxel differs (else the store was not decoded but copied)");
    }
    // And the store is much smaller than the raw one.
    convert(d, "in", "raw", 3, "");
    BOOST_TEST(store_bytes(d / "acc") * 4 < store_bytes(d / "raw"));
    const auto info = ok(d, {"info", (d / "acc").string()}, "info");
    BOOST_TEST(info.out.find("codec:    zfp:accuracy=0.001") != std::string::npos, info.out);
    BOOST_TEST(info.out.find("error:    max abs error <= 0.001") != std::string::npos, info.out);
}

BOOST_AUTO_TEST_CASE(zfp_rate_8_frames_lie_within_45_db_of_the_raw_stores_frames) {
    const temp_dir d;
    synth(d, "in", "48", "f32", 2);
    convert(d, "in", "raw", 2, "");
    convert(d, "in", "z8", 2, "zfp:rate=8");
    // A quarter of the raw store, plus the partial blocks of zfp's 4^3 at the bricks' faces.
    BOOST_TEST(store_bytes(d / "z8") * 10 <= store_bytes(d / "raw") * 3);
    render(d, "raw", "raw_out", with(orbit, {"-P", "2", "--distribution", "direct"}));
    render(d, "z8", "z8_out", with(orbit, {"-P", "2", "--distribution", "direct"}));
    const auto names = frames_of(d / "raw_out");
    BOOST_TEST_REQUIRE(names.size() == 2u);
    for (const auto& f : names) {
        const frame_diff c = compare(d / "raw_out" / f, d / "z8_out" / f);
        BOOST_TEST(c.sum > 1.0, f);
        BOOST_TEST(c.psnr_db >= 45.0, f << ": PSNR " << c.psnr_db << " dB");
        BOOST_TEST(c.worst > 0.0f, f << ": lossy, so the frames differ somewhere");
    }
    const auto info = ok(d, {"info", (d / "z8").string()}, "info");
    BOOST_TEST(info.out.find("codec:    zfp:rate=8") != std::string::npos, info.out);
    BOOST_TEST(info.out.find("error:    8 bits per value") != std::string::npos, info.out);
}

BOOST_AUTO_TEST_CASE(a_lossless_store_renders_frames_bit_identical_to_the_raw_stores) {
    const temp_dir d;
    for (const char* type : {"f32", "u8"}) {
        const std::string t = type;
        synth(d, "in_" + t, "40x32x36", t, 2);
        convert(d, "in_" + t, "raw_" + t, 2, "");
        convert(d, "in_" + t, "ll_" + t, 2, "lossless");
        BOOST_TEST(store_bytes(d / ("ll_" + t)) < store_bytes(d / ("raw_" + t)));
        // Decoded on the nodes (direct) and by the host (bricks, for 3 nodes).
        for (const auto& [name, args] : std::vector<std::pair<std::string, std::vector<std::string>>>{
                 {"direct", {"-P", "2", "--distribution", "direct"}}, {"bricks3", {"-P", "3", "--distribution", "bricks"}}}) {
            render(d, "raw_" + t, "raw_" + t + name, with(orbit, args));
            render(d, "ll_" + t, "ll_" + t + name, with(orbit, args));
            const auto names = frames_of(d / ("raw_" + t + name));
            BOOST_TEST_REQUIRE(names.size() == 2u);
            // Every pixel bit for bit (the files differ in the input path their headers name).
            for (const auto& f : names) {
                const auto a = tvvr::output::read_exr(d / ("raw_" + t + name) / f), b = tvvr::output::read_exr(d / ("ll_" + t + name) / f);
                BOOST_TEST((a.image.rgba == b.image.rgba), t << " " << name << " " << f);
                BOOST_TEST(compare(d / ("raw_" + t + name) / f, d / ("ll_" + t + name) / f).sum > 1.0);
            }
        }
    }
    const auto info = ok(d, {"info", (d / "ll_f32").string()}, "info");
    BOOST_TEST(info.out.find("codec:    lossless") != std::string::npos, info.out);
    BOOST_TEST(info.out.find("error:    exact") != std::string::npos, info.out);
}

BOOST_AUTO_TEST_CASE(every_p_and_partitioning_of_a_compressed_store_gives_its_single_node_frame) {
    const temp_dir d;
    synth(d, "in", "40x36x32", "f32", 3);
    convert(d, "in", "z", 2, "zfp:rate=10");
    render(d, "z", "p1", with(orbit, {"-P", "1"}));
    BOOST_TEST_REQUIRE(frames_of(d / "p1").size() == 2u);
    const std::vector<std::pair<std::string, std::vector<std::string>>> runs = {
        {"direct_p2", {"-P", "2", "--distribution", "direct"}},
        {"direct_p4_l2", {"-P", "4", "-L", "2", "--distribution", "direct"}},
        {"bricks_p3", {"-P", "3", "--distribution", "bricks"}},
        {"slices_p2", {"-P", "2", "--distribution", "slices"}},
        {"bricks_p4_l2", {"-P", "4", "-L", "2", "--distribution", "bricks"}},
    };
    for (const auto& [name, args] : runs) {
        render(d, "z", name, with(orbit, args));
        for (const auto& f : frames_of(d / "p1")) {
            const frame_diff c = compare(d / "p1" / f, d / name / f);
            BOOST_TEST(c.sum > 1.0, name << " " << f);
            BOOST_TEST(c.worst <= 1e-3f, name << " " << f << ": largest difference " << c.worst);  // half floats: one step
        }
    }
}

BOOST_AUTO_TEST_CASE(a_corrupt_or_cut_compressed_brick_is_one_line_naming_the_file_and_brick) {
    const temp_dir d;
    synth(d, "in", "40x36x32", "f32", 3);
    convert(d, "in", "z", 2, "zfp:rate=8");
    // A bit flipped in brick 1 of step 1 (its offset from the index's "stored" row).
    {
        const auto text = read_all(d / "z/bricked.json");
        BOOST_TEST_REQUIRE(text.find("\"stored\"") != std::string::npos);
        const fs::path f = d / "z/step_0001.bricks";
        std::fstream io(f, std::ios::in | std::ios::out | std::ios::binary);
        io.seekg(-100, std::ios::end);  // inside the last brick: brick 1
        char c = 0;
        io.read(&c, 1);
        io.seekp(-100, std::ios::end);
        c = static_cast<char>(c ^ 0x10);
        io.write(&c, 1);
    }
    for (const auto& [dist, P] : std::vector<std::pair<std::string, std::string>>{{"direct", "2"}, {"bricks", "2"}}) {
        // --range wider than the data, so that no clipping warning for step 0 (on the host's
        // decode) can race the error line of step 1, whatever the index records.
        const auto r = run_tvvr({"render", (d / "z").string(), "-o", (d / ("out_" + dist)).string(), "-q", "-P", P,
                                 "--distribution", dist, "--format", "exr", "--image", "32x32", "--range", "-1,4"},
                                d / "err");
        BOOST_TEST(r.status == 1, dist);
        BOOST_TEST(lines_of(r.err) == 1u, dist << ": " << r.err);
        BOOST_TEST(r.err.find("step_0001.bricks: brick 1: corrupt") != std::string::npos, dist << ": " << r.err);
        // The frame before the bad step, where written, is whole.
        if (fs::exists(d / ("out_" + dist) / "frame_0000.exr"))
            BOOST_TEST(tvvr::output::read_exr(d / ("out_" + dist) / "frame_0000.exr").image.rgba.size() == 32u * 32u * 4u);
    }
    // Step 2's file cut inside brick 1: refused at open, naming the file and the brick.
    fs::resize_file(d / "z/step_0002.bricks", fs::file_size(d / "z/step_0002.bricks") - 10);
    for (const std::string cmd : {"render", "info"}) {
        std::vector<std::string> a = {cmd, (d / "z").string()};
        if (cmd == "render") a.insert(a.end(), {"-o", (d / "out_cut").string(), "-q"});
        const auto r = run_tvvr(a, d / "err");
        BOOST_TEST(r.status == 1, cmd);
        BOOST_TEST(lines_of(r.err) == 1u, cmd << ": " << r.err);
        BOOST_TEST(r.err.find("step_0002.bricks: brick 1 is cut short") != std::string::npos, cmd << ": " << r.err);
    }
    BOOST_TEST(!fs::exists(d / "out_cut"));
}

BOOST_AUTO_TEST_CASE(bad_compress_values_are_usage_errors_naming_the_accepted_forms) {
    const temp_dir d;
    synth(d, "in", "8", "u8", 1);
    for (const std::string v : {"gzip", "zfp:rate=0", "zfp:rate=65", "zfp:rate=x", "zfp:accuracy=-1", "zfp:accuracy=nan", "zfp", ""}) {
        const auto r = run_tvvr({"convert", (d / "in").string(), "-o", (d / "out").string(), "--bricks", "2", "--compress", v}, d / "err");
        BOOST_TEST(r.status == 2, "'" << v << "'");
        BOOST_TEST(lines_of(r.err) == 1u, "'" << v << "': " << r.err);
        BOOST_TEST(r.err.find("zfp:rate=R") != std::string::npos, "'" << v << "': " << r.err);
        BOOST_TEST(r.err.find("lossless") != std::string::npos, "'" << v << "': " << r.err);
        BOOST_TEST(!fs::exists(d / "out"));
    }
    // Well formed, but zfp takes float and double voxels only: an error of the input (1).
    const auto r = run_tvvr({"convert", (d / "in").string(), "-o", (d / "out").string(), "--bricks", "2", "--compress", "zfp:rate=8"}, d / "err");
    BOOST_TEST(r.status == 1);
    BOOST_TEST(r.err == "tvvr: --compress zfp:rate=8: zfp compresses float and double voxels, and these are uint8; use --compress lossless\n");
    BOOST_TEST(!fs::exists(d / "out"));
}

namespace {
// The values of column `name` of a metrics CSV's frame rows (the first table, up to a blank line).
std::vector<std::string> csv_column(const fs::path& csv, const std::string& name) {
    std::istringstream in(read_all(csv));
    std::string line;
    std::getline(in, line);
    auto split = [](const std::string& l) {
        std::vector<std::string> v;
        std::stringstream ss(l);
        for (std::string f; std::getline(ss, f, ',');) v.push_back(f);
        return v;
    };
    const auto header = split(line);
    const auto at = std::find(header.begin(), header.end(), name);
    BOOST_TEST_REQUIRE((at != header.end()), csv << " has no column " << name);
    std::vector<std::string> values;
    while (std::getline(in, line) && !line.empty()) values.push_back(split(line).at(static_cast<std::size_t>(at - header.begin())));
    return values;
}
}  // namespace

BOOST_AUTO_TEST_CASE(a_zfp_rate_8_store_renders_host_distributed_without_clipping_and_equal_to_direct) {
    const temp_dir d;
    synth(d, "in", "40x36x32", "f32", 3);
    convert(d, "in", "z", 2, "zfp:rate=8");
    // The index keeps the input's range and the decoded values' (wider: zfp's error).
    const auto idx = nlohmann::json::parse(read_all(d / "z/bricked.json"));
    BOOST_TEST_REQUIRE(idx.contains("decoded_range"));
    BOOST_TEST(idx.at("step_ranges").size() == 3u);
    BOOST_TEST(idx.at("range_chosen") == false);
    const double in_lo = idx.at("range").at(0), in_hi = idx.at("range").at(1);
    const double dec_lo = idx.at("decoded_range").at(0), dec_hi = idx.at("decoded_range").at(1);
    BOOST_TEST((dec_lo < in_lo || dec_hi > in_hi), "decoded " << dec_lo << " .. " << dec_hi << ", input " << in_lo << " .. " << in_hi);
    const auto info = ok(d, {"info", (d / "z").string()}, "info");
    BOOST_TEST(info.out.find("decoded:  values ") != std::string::npos, info.out);

    // Host-distributed (the host decodes and counts clipped voxels) at P = 1 and 2, and direct.
    const std::vector<std::pair<std::string, std::vector<std::string>>> runs = {
        {"host_p1", {"-P", "1"}},
        {"host_p2", {"-P", "2", "--distribution", "bricks"}},
        {"direct_p2", {"-P", "2", "--distribution", "direct"}},
    };
    for (const auto& [name, args] : runs) {
        std::vector<std::string> a = {"render", (d / "z").string(), "-o", (d / name).string(), "-q", "--format", "exr",
                                      "--image", "64x56", "--annotate", "none", "--metrics", (d / (name + ".csv")).string()};
        a.insert(a.end(), args.begin(), args.end());
        a.insert(a.end(), orbit.begin(), orbit.end());
        const auto r = ok(d, a, name);
        BOOST_TEST(r.err.find("clipped") == std::string::npos, name << ": " << r.err);
        if (name != "direct_p2")  // the direct distribution does not count (the host reads no step)
            for (const auto& c : csv_column(d / (name + ".csv"), "clipped")) BOOST_TEST(std::stod(c) == 0.0, name);
    }
    BOOST_TEST_REQUIRE(frames_of(d / "host_p1").size() == 2u);
    for (const std::string other : {"host_p2", "direct_p2"})
        for (const auto& f : frames_of(d / "host_p1")) {
            const frame_diff c = compare(d / "host_p1" / f, d / other / f);
            BOOST_TEST(c.sum > 1.0, other << " " << f);
            BOOST_TEST(c.worst <= 1e-3f, other << " " << f << ": largest difference " << c.worst);  // half floats: one step
        }

    // A version-2 index from before the decoded ranges were kept still opens and renders, with
    // its input range: the host's decode then reports the decoded values outside it.
    auto old = idx;
    old.erase("decoded_range");
    old.erase("step_ranges");
    old.erase("range_chosen");
    { std::ofstream(d / "z/bricked.json") << old.dump(1) << "\n"; }
    const auto r = ok(d, {"render", (d / "z").string(), "-o", (d / "old").string(), "-q", "--format", "exr", "--image", "32x32",
                          "-P", "2", "--distribution", "bricks"}, "old");
    BOOST_TEST(r.err.find("were clipped to its ends") != std::string::npos, r.err);
    const auto old_info = ok(d, {"info", (d / "z").string()}, "old-info");
    BOOST_TEST(old_info.out.find("decoded:  values not recorded") != std::string::npos, old_info.out);
}

BOOST_AUTO_TEST_CASE(a_range_chosen_at_convert_is_kept_as_chosen_in_a_lossy_store) {
    const temp_dir d;
    synth(d, "in", "24x20x16", "f32", 2);
    ok(d, {"convert", (d / "in").string(), "-o", (d / "z").string(), "--bricks", "2", "--compress", "zfp:rate=8", "--range", "0,1.5"},
       "convert");
    const auto idx = nlohmann::json::parse(read_all(d / "z/bricked.json"));
    BOOST_TEST(idx.at("range_chosen") == true);
    const auto info = ok(d, {"info", (d / "z").string()}, "info");
    BOOST_TEST(info.out.find("range:    0 .. 1.5 (from headers)") != std::string::npos, info.out);
}
