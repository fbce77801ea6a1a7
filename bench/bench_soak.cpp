// tvvr-bench soak: a long series of small volumes rendered several times over in one process, with
// resident memory and open file descriptors sampled as it goes: both must stay flat.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "bench_common.hpp"
#include "pipeline/animator.hpp"
#include "volume/series.hpp"
#include "volume/synth.hpp"

namespace tvvr::bench {
namespace {

namespace fs = std::filesystem;

struct soak_options {
    std::string csv;
    int steps = 1000;
    int size = 20;
    int passes = 2;
    int every = 50;
    int processors = 2;
    int partitions = 1;
    int image = 64;
    std::string dir;  // where the series and frames go (default: a fresh folder under /tmp)
};

// Resident set in KiB, from /proc/self/statm (its second field, in pages).
long rss_kib() {
    std::ifstream in("/proc/self/statm");
    long size = 0, resident = 0;
    in >> size >> resident;
    return resident * (sysconf(_SC_PAGESIZE) / 1024);
}

// Open file descriptors: the entries of /proc/self/fd, less the one the listing itself holds.
int open_fds() {
    int n = 0;
    std::error_code ec;
    for (auto it = fs::directory_iterator("/proc/self/fd", ec); !ec && it != fs::directory_iterator(); it.increment(ec)) ++n;
    return n - 1;
}

void run(const soak_options& o) {
    const fs::path root = o.dir.empty() ? fs::temp_directory_path() / ("tvvr-soak-" + std::to_string(::getpid())) : fs::path(o.dir);
    const fs::path in_dir = root / "series", out_dir = root / "frames";
    // The temporary folder goes however the soak ends (a run refused for memory left it).
    struct remove_at_end {
        fs::path dir;
        ~remove_at_end() {
            std::error_code ignore;
            if (!dir.empty()) fs::remove_all(dir, ignore);
        }
    } cleanup{o.dir.empty() ? root : fs::path()};
    fs::create_directories(in_dir);
    const dims3 d{o.size, o.size, o.size};
    std::printf("soak: writing %d steps of %dx%dx%d uint8 to %s\n", o.steps, o.size, o.size, o.size, in_dir.c_str());
    write_synth_series(in_dir, d, scalar_type::u8, o.steps);
    const series s = open_series({in_dir.string()});

    csv_writer csv(o.csv, "steps,size,P,L,image,pass,frames_done,rss_kib,open_fds,elapsed_s");
    const double t0 = now_s();
    auto sample = [&](int pass, int done) {
        char row[256];
        std::snprintf(row, sizeof row, "%d,%d,%d,%d,%d,%d,%d,%ld,%d,%.3f", o.steps, o.size, o.processors, o.partitions, o.image,
                      pass, done, rss_kib(), open_fds(), now_s() - t0);
        csv.row(row);
    };
    struct extremes {
        long rss_first = 0, rss_last = 0, rss_max = 0;
        int fds_first = 0, fds_last = 0, fds_max = 0;
    };
    std::vector<extremes> per_pass(static_cast<std::size_t>(o.passes));
    const long rss_before = rss_kib();
    const int fds_before = open_fds();
    sample(0, 0);
    for (int pass = 1; pass <= o.passes; ++pass) {
        pipeline::options po;
        po.flow.processors = o.processors;
        po.flow.partitions = o.partitions;
        po.io.readahead = 2;
        po.view.camera.width = po.view.camera.height = o.image;
        po.view.camera.orbit_deg_per_frame = 0.5;
        po.output.out_dir = out_dir;
        po.output.format = pipeline::frame_format::png;
        po.view.range = value_range{0, 255};
        extremes& e = per_pass[static_cast<std::size_t>(pass - 1)];
        // Called on the host thread as each frame appears; /proc reads are cheap next to a frame.
        const pipeline::progress_fn on_frame = [&](int done, int total) {
            if (done % o.every != 0 && done != total) return;
            const long r = rss_kib();
            const int f = open_fds();
            if (e.rss_first == 0) {
                e.rss_first = r;
                e.fds_first = f;
            }
            e.rss_last = r;
            e.fds_last = f;
            e.rss_max = std::max(e.rss_max, r);
            e.fds_max = std::max(e.fds_max, f);
            sample(pass, done);
        };
        const pipeline::result r = pipeline::animate(s, po, on_frame);
        if (static_cast<int>(r.log.frames.size()) != o.steps)
            throw std::runtime_error("pass " + std::to_string(pass) + " made " + std::to_string(r.log.frames.size()) + " frames");
    }
    sample(o.passes + 1, 0);  // after every run has ended and joined its threads
    std::printf("soak: before: rss %ld KiB, %d fds\n", rss_before, fds_before);
    for (int p = 0; p < o.passes; ++p) {
        const auto& e = per_pass[static_cast<std::size_t>(p)];
        std::printf("soak: pass %d: rss %ld -> %ld KiB (max %ld), fds %d -> %d (max %d)\n", p + 1, e.rss_first, e.rss_last,
                    e.rss_max, e.fds_first, e.fds_last, e.fds_max);
    }
    std::printf("soak: after: rss %ld KiB, %d fds\n", rss_kib(), open_fds());
}

}  // namespace

void add_soak_bench(CLI::App& app, int& status) {
    auto opt = std::make_shared<soak_options>();
    auto* sub = app.add_subcommand("soak", "render a long series of small volumes several times in one process; sample RSS and fds");
    sub->add_option("--csv", opt->csv, "CSV file to append rows to")->required();
    sub->add_option("--steps", opt->steps, "steps in the series")->check(CLI::Range(2, 100000));
    sub->add_option("--size", opt->size, "volume edge in voxels")->check(CLI::Range(4, 256));
    sub->add_option("--passes", opt->passes, "times the whole series is rendered")->check(CLI::Range(1, 100));
    sub->add_option("--every", opt->every, "sample every N frames")->check(CLI::Range(1, 100000));
    sub->add_option("-P", opt->processors, "rendering nodes")->check(CLI::Range(1, 64));
    sub->add_option("-L", opt->partitions, "groups")->check(CLI::Range(1, 64));
    sub->add_option("--image", opt->image, "frame edge in pixels")->check(CLI::Range(8, 4096));
    sub->add_option("--dir", opt->dir, "folder for the series and frames (kept); default a temporary one");
    sub->callback([opt, &status] {
        run(*opt);
        status = 0;
    });
}

}  // namespace tvvr::bench
