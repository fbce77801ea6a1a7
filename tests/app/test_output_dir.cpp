// The output directory knows its run (issue 15), through the real binary: the manifest beside
// the frames, --resume that keeps only the same run's frames (across -P and -L, which are
// recorded but not part of the run, and with --movie), a directory of another run refused unless
// --overwrite, and every output and option checked before the output directory is made. And it
// is the run's alone (issue 31): temporaries never written through a planted link, one run at a
// time (the lock), --overwrite removing only the names tvvr writes.
#include <boost/test/unit_test.hpp>

#include <signal.h>

#include <algorithm>
#include <chrono>
#include <thread>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <vector>

#include "support/files.hpp"
#include "support/spawn.hpp"
#include "support/temp_dir.hpp"
#include "app_helpers.hpp"

namespace fs = std::filesystem;
using tvvr::test::app::lines_of;
using tvvr::test::read_all;
using tvvr::test::snapshot;
using tvvr::test::temp_dir;
using tvvr::testing::child_result;
using tvvr::testing::run_program;
using tvvr::testing::run_tvvr;
using clock_type = std::chrono::steady_clock;

namespace {



void synth(const temp_dir& d, const std::string& out, int steps) {
    const auto r = run_tvvr({"synth", "-o", (d / out).string(), "--size", "12", "--steps", std::to_string(steps)}, d / "synth.err");
    BOOST_TEST_REQUIRE(r.status == 0, r.err);
}

// tvvr render IN -o OUT ARGS... (-P 2 and --image 24x24 unless ARGS give them), stdout kept;
// -L auto's cache in the temp dir.
child_result render(const temp_dir& d, const std::string& in, const std::string& out, std::vector<std::string> args) {
    std::vector<std::string> all = {"render", (d / in).string(), "-o", (d / out).string()};
    auto has = [&](const std::string& o) { return std::find(args.begin(), args.end(), o) != args.end(); };
    if (!has("-P")) all.insert(all.end(), {"-P", "2"});
    if (!has("--image")) all.insert(all.end(), {"--image", "24x24"});
    if (!has("--format")) all.insert(all.end(), {"--format", "exr"});  // these tests compare EXR frames
    all.insert(all.end(), args.begin(), args.end());
    const std::string cache = (d / "cache").string();
    return run_program(tvvr::testing::tvvr_binary().string(), all, d / "err", d / "out",
                       [cache] { setenv("XDG_CACHE_HOME", cache.c_str(), 1); });
}

// Names in `dir` that are temporaries of tvvr's (a dot first, ".tmp" last), links included.
std::vector<std::string> temporaries_in(const fs::path& dir) {
    std::vector<std::string> v;
    for (const auto& e : fs::directory_iterator(dir)) {
        const std::string n = e.path().filename().string();
        if (n.size() > 4 && n[0] == '.' && n.ends_with(".tmp")) v.push_back(n);
    }
    std::sort(v.begin(), v.end());
    return v;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(output_dir)

BOOST_AUTO_TEST_CASE(a_run_writes_its_manifest_and_a_directory_of_another_run_is_refused_unless_overwrite) {
    temp_dir d;
    synth(d, "long", 6);
    synth(d, "short", 3);
    BOOST_TEST_REQUIRE(render(d, "long", "o", {"-q"}).status == 0);
    const std::string manifest = read_all(d / "o/tvvr_run.json");
    for (const std::string field : {"\"tvvr\"", "\"series.files\"", "\"image\": \"24x24\"", "\"step\"", "\"tf\"", "\"L\": \"1\""})
        BOOST_TEST(manifest.find(field) != std::string::npos, field);
    // The same run again renders over its own frames.
    BOOST_TEST(render(d, "long", "o", {"-q"}).status == 0);
    const auto before = snapshot(d / "o");
    BOOST_TEST(before.size() == 7u);  // 6 frames and the manifest
    // Another run into it: refused with one line naming what differs, nothing touched (today 3 new
    // frames over 6 old left 6, and ffmpeg mixed two runs).
    struct other {
        std::string in;
        std::vector<std::string> args;
        std::string why;
    };
    const std::vector<other> others = {
        {"short", {"-q"}, "series.steps 6 there, 3 here"},
        {"long", {"-q", "--image", "32x24"}, "image 24x24 there, 32x24 here"},
        {"long", {"-q", "--step", "0.5"}, "step 1 there, 0.5 here"},
        {"long", {"-q", "--tf", "hot"}, "tf vorticity there, hot here"},
    };
    for (const auto& o : others) {
        const auto r = render(d, o.in, "o", o.args);
        BOOST_TEST_CONTEXT(o.why << ": " << r.err) {
            BOOST_TEST(r.status == 1);
            BOOST_TEST(lines_of(r.err) == 1u);
            BOOST_TEST(r.err.find("holds 6 frames of another run (" + o.why + "); give --overwrite") != std::string::npos);
            BOOST_TEST((snapshot(d / "o") == before));
        }
    }
    // --overwrite clears them first: 3 frames and the new manifest, none of the old 6.
    const auto r = render(d, "short", "o", {"-q", "--overwrite"});
    BOOST_TEST_REQUIRE(r.status == 0, r.err);
    const auto after = snapshot(d / "o");
    BOOST_TEST(after.size() == 4u);
    BOOST_TEST(after.count("frame_0003.exr") == 0u);
    BOOST_TEST(after.at("tvvr_run.json").find("\"series.steps\": \"3\"") != std::string::npos);
    // Frames without a manifest (another program's, an older tvvr's) are another run too; the
    // user's own files stay through --overwrite.
    fs::create_directory(d / "bare");
    fs::copy_file(d / "o/frame_0000.exr", d / "bare/frame_0000.exr");
    d.write("bare/notes.txt", "keep me");
    const auto bare = render(d, "short", "bare", {"-q"});
    BOOST_TEST(bare.status == 1);
    BOOST_TEST(bare.err.find("bare: holds 1 frames of another run (no tvvr_run.json says what made them)") != std::string::npos, bare.err);
    BOOST_TEST(render(d, "short", "bare", {"-q", "--overwrite"}).status == 0);
    BOOST_TEST(read_all(d / "bare/notes.txt") == "keep me");
}

BOOST_AUTO_TEST_CASE(resume_keeps_only_the_frames_of_the_same_run_and_the_result_equals_an_uninterrupted_run) {
    temp_dir d;
    synth(d, "in", 6);
    BOOST_TEST_REQUIRE(render(d, "in", "whole", {"-q"}).status == 0);
    BOOST_TEST_REQUIRE(render(d, "in", "o", {"-q"}).status == 0);
    fs::remove(d / "o/frame_0002.exr");
    d.write("o/frame_0004.exr", "not an EXR");  // a frame that does not read back
    const auto r = render(d, "in", "o", {"--resume"});
    BOOST_TEST_REQUIRE(r.status == 0, r.err);
    BOOST_TEST(r.out.find("--resume: 4 of 6 frames are there and valid; rendering 2") != std::string::npos, r.out);
    BOOST_TEST((snapshot(d / "o") == snapshot(d / "whole")));
    // Resuming with other settings keeps nothing of them: refused, naming the difference (today
    // it kept frames of another image size, step or transfer function).
    fs::remove(d / "o/frame_0001.exr");
    for (const auto& [args, why] : std::vector<std::pair<std::vector<std::string>, std::string>>{
             {{"--image", "32x24"}, "image 24x24 there, 32x24 here"},
             {{"--step", "0.5"}, "step 1 there, 0.5 here"},
             {{"--tf", "hot"}, "tf vorticity there, hot here"},
             {{"--sampling", "preintegrated"}, "sampling jitter there, preintegrated here"},
             {{"--frames", "9"}, "frames one per step there, 9 here"},
             {{"--steps", "1:4"}, "steps all there, 1:4:1 here"}}) {
        std::vector<std::string> a = {"--resume"};
        a.insert(a.end(), args.begin(), args.end());
        const auto x = render(d, "in", "o", a);
        BOOST_TEST_CONTEXT(why << ": " << x.err) {
            BOOST_TEST(x.status == 1);
            BOOST_TEST(lines_of(x.err) == 1u);
            BOOST_TEST(x.err.find("--resume: its 5 frames are of another run (" + why + ")") != std::string::npos);
        }
    }
    // --resume --overwrite: another run's frames go, every frame is rendered.
    const auto o = render(d, "in", "o", {"--resume", "--overwrite", "--image", "32x24"});
    BOOST_TEST_REQUIRE(o.status == 0, o.err);
    BOOST_TEST(o.out.find("replacing them, rendering 6") != std::string::npos, o.out);
    BOOST_TEST(snapshot(d / "o").size() == 7u);
}

BOOST_AUTO_TEST_CASE(a_colour_map_that_a_camera_path_keyframe_names_is_part_of_the_run) {
    // The path file is unchanged, the map it names changed: another run's pixels, so the frames
    // are refused as another run's (the manifest digests the keyframes' maps, found beside the
    // path's JSON as the render finds them).
    temp_dir d;
    synth(d, "in", 3);
    auto map = [&](const std::string& last_colour) {
        d.write("map.json", R"([{"Name": "two", "ColorSpace": "RGB", "RGBPoints": [0, 0, 0, 1, 1, )" + last_colour +
                                R"(], "Points": [0, 0, 0.5, 0, 1, 0.8, 0.5, 0]}])");
    };
    map("1, 0, 0");
    d.write("path.json", R"({"keyframes": [{"frame": 0, "azimuth": 10, "tf": "map.json"}, {"frame": 2, "azimuth": 40}]})");
    const std::vector<std::string> args = {"-q", "--camera-path", (d / "path.json").string()};
    const auto first = render(d, "in", "o", args);
    BOOST_TEST_REQUIRE(first.status == 0, first.err);
    BOOST_TEST(render(d, "in", "o", args).status == 0);  // the same run again
    const auto before = snapshot(d / "o");
    map("0, 1, 0");
    const auto r = render(d, "in", "o", args);
    BOOST_TEST(r.status == 1);
    BOOST_TEST(r.err.find("holds 3 frames of another run (camera-path.tfs ") != std::string::npos, r.err);
    BOOST_TEST((snapshot(d / "o") == before));
    std::vector<std::string> resume = args;
    resume.push_back("--resume");
    const auto x = render(d, "in", "o", resume);
    BOOST_TEST(x.status == 1);
    BOOST_TEST(x.err.find("--resume: its 3 frames are of another run (camera-path.tfs ") != std::string::npos, x.err);
}

BOOST_AUTO_TEST_CASE(resume_keeps_the_frames_across_p_and_l_and_renders_the_rest_at_the_new_ones) {
    // A batch job restarted on a node with another core count: P and L are recorded, not part of
    // the run's identity. The frames there stay as they are; the missing ones are those a whole
    // run at the new P and L makes.
    temp_dir d;
    synth(d, "in", 6);
    BOOST_TEST_REQUIRE(render(d, "in", "o", {"-q", "-L", "2"}).status == 0);
    BOOST_TEST_REQUIRE(render(d, "in", "p3", {"-q", "-P", "3", "-L", "1"}).status == 0);
    const auto there = snapshot(d / "o");
    const auto at_p3 = snapshot(d / "p3");
    fs::remove(d / "o/frame_0003.exr");
    fs::remove(d / "o/frame_0005.exr");
    const auto r = render(d, "in", "o", {"-P", "3", "-L", "1", "--resume"});
    BOOST_TEST_REQUIRE(r.status == 0, r.err);
    BOOST_TEST(r.out.find("--resume: 4 of 6 frames are there and valid; rendering 2") != std::string::npos, r.out);
    const auto after = snapshot(d / "o");
    for (const char* kept : {"frame_0000.exr", "frame_0001.exr", "frame_0002.exr", "frame_0004.exr"})
        BOOST_TEST(after.at(kept) == there.at(kept), kept);
    for (const char* made : {"frame_0003.exr", "frame_0005.exr"}) BOOST_TEST(after.at(made) == at_p3.at(made), made);
    BOOST_TEST(read_all(d / "o/tvvr_run.json").find("\"P\": \"3\"") != std::string::npos);  // recorded
    // -L auto resumes too, whatever L it chooses.
    fs::remove(d / "o/frame_0001.exr");
    const auto a = render(d, "in", "o", {"-L", "auto", "--resume", "-q"});
    BOOST_TEST_REQUIRE(a.status == 0, a.err);
    BOOST_TEST(fs::exists(d / "o/frame_0001.exr"));
    BOOST_TEST(snapshot(d / "o").size() == 7u);
}

BOOST_AUTO_TEST_CASE(resume_with_a_movie_renders_the_missing_frames_then_makes_the_movie_from_the_files) {
    temp_dir d;
    synth(d, "in", 3);
    const std::vector<std::string> args = {"--frames", "5", "--format", "png", "--movie", (d / "o/m.mp4").string()};  // PNG
    std::vector<std::string> first = args;
    first.push_back("-q");
    BOOST_TEST_REQUIRE(render(d, "in", "o", first).status == 0);
    fs::remove(d / "o/m.mp4");
    fs::remove(d / "o/frame_0002.png");
    std::vector<std::string> resume = args;
    resume.insert(resume.end(), {"--resume", "-P", "1"});
    const auto r = render(d, "in", "o", resume);
    BOOST_TEST_REQUIRE(r.status == 0, r.err);
    BOOST_TEST(r.out.find("rendering 1") != std::string::npos, r.out);
    BOOST_TEST(fs::exists(d / "o/frame_0002.png"));
    BOOST_TEST(fs::file_size(d / "o/m.mp4") > 0u);
    // Every frame there: only the movie is made.
    fs::remove(d / "o/m.mp4");
    const auto again = render(d, "in", "o", resume);
    BOOST_TEST_REQUIRE(again.status == 0, again.err);
    BOOST_TEST(again.out.find("every frame is there; " + (d / "o/m.mp4").string() + " made from their 5 files") != std::string::npos,
               again.out);
    BOOST_TEST(fs::exists(d / "o/m.mp4"));
    // EXR frames cannot make the movie: one line, before anything is written.
    const auto exr = render(d, "in", "e", {"--format", "exr", "--movie", (d / "e.mp4").string(), "--resume"});
    BOOST_TEST(exr.status == 1);
    BOOST_TEST(lines_of(exr.err) == 1u);
    BOOST_TEST(exr.err.find("with --resume: the movie is made from the PNG frame files, so it needs --format png or both") !=
                   std::string::npos,
               exr.err);
    BOOST_TEST(!fs::exists(d / "e"));
}

BOOST_AUTO_TEST_CASE(every_output_and_option_is_checked_before_the_output_directory_is_made) {
    temp_dir d;
    synth(d, "in", 3);
    d.write("other.csv", "a,b\n1,2\n");
    d.write("path.json", R"({"keyframes": [{"frame": 0, "azimuth": 0}, {"frame": 2, "distance": -1}]})");
    struct refused {
        std::vector<std::string> args;
        std::string why;
        int status = 1;  // 2: a value the option does not take, a usage error
    };
    const std::vector<refused> cases = {
        {{"--metrics", (d / "no/m.csv").string()}, "--metrics " + (d / "no/m.csv").string() + ": the directory"},
        {{"--summary", (d / "no/s.csv").string()}, "does not exist"},
        {{"--summary", (d / "other.csv").string()}, "other.csv: summary header differs at column 1: the file has 'a', this run writes 'P'"},
        {{"--tf", (d / "none.json").string()}, "none.json"},
        // Only the create fails under /proc (root may write anywhere else): it failed after every frame.
        {{"--metrics", "/proc/m.csv"}, "--metrics /proc/m.csv: cannot create a file in /proc"},
        {{"--movie", (d / "no/m.mp4").string()}, "m.mp4: the directory " + (d / "no").string() + " does not exist"},
        {{"--azimuth", "nan"}, "--azimuth: must be a finite number of degrees"},
        {{"--distance", "0"}, "--distance 0: must be positive"},
        {{"--fov", "180"}, "--fov 180: the field of view must lie in (0, 180) degrees"},
        {{"--up", "1e308,1e308,0"}, "--up 1e+308,1e+308,0: its length overflows a double"},
        {{"--up", "0,0,0"}, "--up 0,0,0: must not be zero"},
        {{"--zoom", "0"}, "--zoom 0: must be positive and finite"},
        {{"--zoom", "inf"}, "--zoom inf: must be positive and finite"},
        {{"--roll", "nan"}, "--roll: must be a finite number of degrees"},
        {{"--elevation", "inf"}, "--elevation: must be a finite number of degrees"},
        {{"--distance", "inf"}, "--distance: must be finite"},
        {{"--orbit", "1e308"}, "--orbit 1e+308: the azimuth reaches inf degrees at frame 2, beyond +-1e9 (the limit)"},
        {{"--camera-path", (d / "path.json").string()}, "\"distance\" must be positive"},
        {{"--sampling", "smooth"}, "--sampling smooth: expected one of jitter, preintegrated, preintegrated+jitter or plain (see tvvr render --help)", 2},
        {{"--sampling", "preintegrated+jitter", "--step", "2.5"},
         "--sampling preintegrated+jitter with --step 2.5: a frame split into 2 bricks needs a step of at most 2 voxels"},
        {{"--step", "1e-9"}, "--step 1e-09: 2.08e+10 samples per ray through this 12x12x12 volume, more than the limit of 1e+06"},
        {{"--image", "16384x16384", "--step", "0.002"}, "--image 16384x16384 with --step 0.002: 2.79e+12 samples per frame, more than the limit of 1e+12"},
    };
    for (const auto& c : cases) {
        std::vector<std::string> a = {"-q"};
        a.insert(a.end(), c.args.begin(), c.args.end());
        const auto r = render(d, "in", "made/out", a);
        BOOST_TEST_CONTEXT(c.why << ": " << r.err) {
            BOOST_TEST(r.status == c.status);
            BOOST_TEST(lines_of(r.err) == 1u);
            BOOST_TEST(r.err.find(c.why) != std::string::npos);
            BOOST_TEST(!fs::exists(d / "made"));  // today it was made first and left empty
        }
    }
}

BOOST_AUTO_TEST_CASE(a_planted_temporary_link_is_never_written_through_nor_renamed_into_the_frames_place) {
    // The fixed ".NAME.tmp" of before: a link there made tvvr overwrite its target, and the rename
    // then put the link in the frame's place. Planted for a frame, the manifest, the metrics CSV
    // and the movie, in a run over its own frames and in a --resume.
    temp_dir d;
    synth(d, "in", 4);
    const std::vector<std::string> args = {"-q", "--format", "png", "--metrics", (d / "o/m.csv").string()};
    BOOST_TEST_REQUIRE(render(d, "in", "ref", {"-q", "--format", "png"}).status == 0);
    auto movie_args = args;
    movie_args.insert(movie_args.end(), {"--movie", (d / "o/m.mp4").string()});
    fs::create_directory(d / "o");  // --metrics checks that its directory is there
    const auto first = render(d, "in", "o", movie_args);
    BOOST_TEST_REQUIRE(first.status == 0, first.err);
    d.write("victim", "the user's file");
    const std::vector<std::string> planted = {".frame_0002.png.tmp", ".tvvr_run.json.tmp", ".m.csv.tmp", ".m.mp4.tmp"};
    for (const auto& n : planted) fs::create_symlink(d / "victim", d / "o" / n);
    auto frames_are_the_references = [&] {
        for (int i = 0; i < 4; ++i) {
            const std::string n = "frame_000" + std::to_string(i) + ".png";
            BOOST_TEST_CONTEXT(n) {
                BOOST_TEST(!fs::is_symlink(d / "o" / n));
                BOOST_TEST((read_all(d / "o" / n) == read_all(d / "ref" / n)));
            }
        }
        BOOST_TEST(!fs::is_symlink(d / "o/tvvr_run.json"));
        BOOST_TEST(!fs::is_symlink(d / "o/m.csv"));
        BOOST_TEST(read_all(d / "victim") == "the user's file");
        BOOST_TEST((temporaries_in(d / "o") == std::vector<std::string>{".frame_0002.png.tmp", ".m.csv.tmp", ".m.mp4.tmp",
                                                                         ".tvvr_run.json.tmp"}));  // the links, and nothing of tvvr's
    };
    const auto again = render(d, "in", "o", movie_args);
    BOOST_TEST_REQUIRE(again.status == 0, again.err);
    frames_are_the_references();
    BOOST_TEST(!fs::is_symlink(d / "o/m.mp4"));
    BOOST_TEST(fs::file_size(d / "o/m.mp4") > 100u);
    // --resume writes the missing frame beside the planted link, never through it.
    fs::remove(d / "o/frame_0002.png");
    const auto resumed = render(d, "in", "o", {"--resume", "--format", "png", "--metrics", (d / "o/m.csv").string()});
    BOOST_TEST_REQUIRE(resumed.status == 0, resumed.err);
    BOOST_TEST(resumed.out.find("3 of 4 frames are there and valid; rendering 1") != std::string::npos, resumed.out);
    frames_are_the_references();
    // A frame made a link to a valid frame elsewhere (another run's, an archive's) is not the
    // run's own: --resume renders it again, the rename replaces the link, its target stays. It
    // was kept ("4 of 4"), the link left in the frame's place.
    fs::copy_file(d / "ref/frame_0001.png", d / "elsewhere.png");
    fs::remove(d / "o/frame_0001.png");
    fs::create_symlink(d / "elsewhere.png", d / "o/frame_0001.png");
    const std::string elsewhere = read_all(d / "elsewhere.png");
    const auto relinked = render(d, "in", "o", {"--resume", "--format", "png", "--metrics", (d / "o/m.csv").string()});
    BOOST_TEST_REQUIRE(relinked.status == 0, relinked.err);
    BOOST_TEST(relinked.out.find("3 of 4 frames are there and valid; rendering 1") != std::string::npos, relinked.out);
    frames_are_the_references();
    BOOST_TEST(read_all(d / "elsewhere.png") == elsewhere);
}

BOOST_AUTO_TEST_CASE(a_second_run_into_a_directory_in_use_is_refused_at_once_naming_the_holders_pid,
                     *boost::unit_test::timeout(120)) {
    // Two runs at once wrote frames of one and the manifest of the other, and --resume then took
    // the mix for complete. The first run here reads at 0.5 MB/s (8 steps of 1 MB: some 16 s);
    // while it runs, a second of another size is refused, plain, with --resume and with
    // --overwrite, and a synth into it, each at once and touching nothing; then the first is stopped.
    temp_dir d;
    const auto s = run_tvvr({"synth", "-o", (d / "in").string(), "--size", "64", "--steps", "8"}, d / "synth.err");
    BOOST_TEST_REQUIRE(s.status == 0, s.err);
    std::vector<child_result> seconds;
    std::string lock_text;
    std::map<std::string, std::string> before;
    pid_t first_pid = 0;
    const auto first = run_program(
        tvvr::testing::tvvr_binary().string(),
        {"render", (d / "in").string(), "-o", (d / "o").string(), "-P", "2", "--image", "24x24", "-q", "--io-bandwidth", "0.5",
         "--format", "exr"},
        d / "first.err", {}, {}, [&](pid_t pid) {
            first_pid = pid;
            const auto give_up = clock_type::now() + std::chrono::seconds(30);
            while (clock_type::now() < give_up && !fs::exists(d / "o/frame_0000.exr"))
                std::this_thread::sleep_for(std::chrono::milliseconds(5));  // polling a child's output
            lock_text = read_all(d / "o/.tvvr.lock");
            before = snapshot(d / "o");
            for (const std::vector<std::string>& extra : {std::vector<std::string>{}, {"--resume"}, {"--overwrite"}, {"--resume", "--overwrite"}})
            {
                std::vector<std::string> a = {"-q", "--image", "32x24"};
                a.insert(a.end(), extra.begin(), extra.end());
                seconds.push_back(render(d, "in", "o", a));
            }
            // A synth into the directory in use is refused the same way, and writes no step there.
            seconds.push_back(run_tvvr({"synth", "-o", (d / "o").string(), "--size", "16", "--steps", "2"}, d / "synth2.err"));
            BOOST_TEST(!fs::exists(d / "o/synth_000.nrrd"));
            // Nothing of the first run's was touched (its own frames may have come meanwhile; its
            // temporaries come and go).
            for (const auto& [name, bytes] : before)
                if (name[0] != '.') BOOST_TEST((read_all(d / "o" / name) == bytes), name);
            kill(pid, SIGTERM);
        },
        std::chrono::seconds(60));
    BOOST_TEST(first.status == 143, first.err);
    BOOST_TEST(lock_text == std::to_string(first_pid) + "\n");
    BOOST_TEST_REQUIRE(seconds.size() == 5u);
    for (const auto& r : seconds) {
        BOOST_TEST_CONTEXT(r.err) {
            BOOST_TEST(r.status == 1);
            BOOST_TEST(lines_of(r.err) == 1u);
            BOOST_TEST(r.err.find((d / "o").string() + ": in use by another tvvr run (pid " + std::to_string(first_pid) +
                                  "); wait for it to end, or give another -o") != std::string::npos);
        }
    }
    // The lock goes with the run; every frame there is the first run's size, and the next run
    // takes the directory.
    BOOST_TEST(!fs::exists(d / "o/.tvvr.lock"));
    const auto manifest = read_all(d / "o/tvvr_run.json");
    BOOST_TEST(manifest.find("\"image\": \"24x24\"") != std::string::npos, manifest);
    const auto r = render(d, "in", "o", {"--resume"});
    BOOST_TEST_REQUIRE(r.status == 0, r.err);
    const auto whole = render(d, "in", "whole", {"-q"});
    BOOST_TEST_REQUIRE(whole.status == 0, whole.err);
    BOOST_TEST((snapshot(d / "o") == snapshot(d / "whole")));
    // A link planted as the lock file is refused, not followed.
    d.write("victim", "keep");
    fs::create_symlink(d / "victim", d / "o/.tvvr.lock");
    const auto linked = render(d, "in", "o", {"-q"});
    BOOST_TEST(linked.status == 1);
    BOOST_TEST(linked.err.find(".tvvr.lock: cannot create the output directory's lock file") != std::string::npos, linked.err);
    BOOST_TEST(read_all(d / "victim") == "keep");
}

BOOST_AUTO_TEST_CASE(overwrite_removes_only_the_names_tvvr_writes_and_says_how_many) {
    // It removed every frame_<digits>.(png|exr) and .frame_*.tmp, names this run never writes
    // included. Now: this run's names, those the old manifest lists, their temporaries and the
    // manifest; the user's frame_00001.png, frame_1.exr and the rest stay byte for byte.
    temp_dir d;
    synth(d, "long", 6);
    synth(d, "short", 3);
    BOOST_TEST_REQUIRE(render(d, "long", "o", {"-q", "--format", "png"}).status == 0);  // frame_0000..0005.png
    const std::map<std::string, std::string> users = {
        {"frame_00001.png", "a user's file"}, {"frame_1.exr", "another"}, {"frame_0001.png.bak", "a backup"},
        {"frame_0007.png", "not a step of either run"}, {"frame_0002.exr", "under a name this run writes"},
        {".frame_0001.png.notes", "not a temporary"}, {"notes.txt", "keep me"}};
    for (const auto& [n, text] : users) d.write("o/" + n, text);
    d.write("o/.frame_0001.png.tmp", "a temporary of an older tvvr");
    d.write("o/.frame_0004.png.Ab3xY9.tmp", "a temporary of a crashed run");
    // Another run, EXR of 3 steps: it writes frame_0000..0002.exr; the manifest there lists the six
    // PNGs. Removed: 6 PNGs, frame_0002.exr and the 2 temporaries.
    const auto r = render(d, "short", "o", {"--overwrite", "--format", "exr"});
    BOOST_TEST_REQUIRE(r.status == 0, r.err);
    BOOST_TEST(r.out.find("tvvr: --overwrite: removed 9 frame files of another run from " + (d / "o").string() + " (other files stay)") !=
                   std::string::npos,
               r.out);
    const auto after = snapshot(d / "o");
    for (const auto& [n, text] : users)
        if (n != "frame_0002.exr") BOOST_TEST((after.count(n) == 1 && after.at(n) == text), n);
    for (int i = 0; i < 6; ++i) BOOST_TEST(after.count("frame_000" + std::to_string(i) + ".png") == 0u, i);
    for (int i = 0; i < 3; ++i) BOOST_TEST(after.count("frame_000" + std::to_string(i) + ".exr") == 1u, i);
    BOOST_TEST(after.at("frame_0002.exr") != "under a name this run writes");  // removed, then rendered
    BOOST_TEST(after.count(".frame_0001.png.tmp") == 0u);
    BOOST_TEST(after.count(".frame_0004.png.Ab3xY9.tmp") == 0u);
    BOOST_TEST(after.size() == users.size() - 1 + 3 + 1);  // the user's files, 3 frames, the manifest
}

BOOST_AUTO_TEST_SUITE_END()

namespace {

// The width and height a PNG's IHDR chunk gives (bytes 16..23, big-endian).
std::pair<int, int> png_size(const fs::path& p) {
    const std::string b = read_all(p);
    if (b.size() < 24 || b.compare(1, 3, "PNG") != 0) return {0, 0};
    auto be = [&](std::size_t at) {
        return (static_cast<unsigned char>(b[at]) << 24) | (static_cast<unsigned char>(b[at + 1]) << 16) |
               (static_cast<unsigned char>(b[at + 2]) << 8) | static_cast<unsigned char>(b[at + 3]);
    };
    return {static_cast<int>(be(16)), static_cast<int>(be(20))};
}

}  // namespace

BOOST_AUTO_TEST_SUITE(outputs)

BOOST_AUTO_TEST_CASE(frames_are_png_by_default_and_exr_on_request) {
    temp_dir d;
    synth(d, "in", 2);
    BOOST_TEST_REQUIRE(run_tvvr({"render", (d / "in").string(), "-o", (d / "png").string(), "-P", "2", "--image", "24x24", "-q"},
                                d / "err").status == 0);
    BOOST_TEST(fs::exists(d / "png/frame_0001.png"));
    BOOST_TEST(!fs::exists(d / "png/frame_0001.exr"));
    BOOST_TEST((png_size(d / "png/frame_0001.png") == std::pair<int, int>{24, 24}));
    BOOST_TEST_REQUIRE(render(d, "in", "exr", {"-q", "--format", "exr"}).status == 0);
    BOOST_TEST(fs::exists(d / "exr/frame_0001.exr"));
    BOOST_TEST(!fs::exists(d / "exr/frame_0001.png"));
}

BOOST_AUTO_TEST_CASE(a_contact_sheet_tiles_frames_sampled_evenly_over_the_timeline) {
    temp_dir d;
    synth(d, "in", 3);
    // 6 frames, all shown: 3 columns of 2 rows of full-size tiles.
    const auto r = render(d, "in", "o", {"--frames", "6", "--format", "png", "--contact-sheet", (d / "sheet.png").string()});
    BOOST_TEST_REQUIRE(r.status == 0, r.err);
    BOOST_TEST(r.out.find("contact sheet: " + (d / "sheet.png").string()) != std::string::npos, r.out);
    BOOST_TEST((png_size(d / "sheet.png") == std::pair<int, int>{3 * 24, 2 * 24}));
    // 10 tiles of 20 frames: half-size tiles in 4 columns of 3 rows.
    const auto ten = render(d, "in", "p", {"-q", "--frames", "20", "--contact-sheet-frames", "10", "--contact-sheet",
                                            (d / "p/sheet.png").string()});
    BOOST_TEST_REQUIRE(ten.status == 0, ten.err);
    BOOST_TEST((png_size(d / "p/sheet.png") == std::pair<int, int>{4 * 12, 3 * 12}));
    // Refused before anything is written: one line naming the option.
    for (const auto& [args, why] : std::vector<std::pair<std::vector<std::string>, std::string>>{
             {{"--contact-sheet", (d / "s.jpg").string()}, "s.jpg: expected a .png file"},
             {{"--contact-sheet", (d / "s.png").string(), "--no-output"}, "s.png: needs frame files"},
             {{"--contact-sheet", (d / "no/s.png").string()}, "no/s.png"}}) {
        const auto x = render(d, "in", "refused", args);
        BOOST_TEST_CONTEXT(why << ": " << x.err) {
            BOOST_TEST(x.status != 0);
            BOOST_TEST(lines_of(x.err) == 1u);
            BOOST_TEST(x.err.find(why) != std::string::npos);
            BOOST_TEST(!fs::exists(d / "refused"));
        }
    }
}

BOOST_AUTO_TEST_SUITE_END()
