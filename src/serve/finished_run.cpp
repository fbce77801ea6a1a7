// Reading a finished run's directory for tvvr view (see finished_run.hpp).
#include "serve/finished_run.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <set>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "common/error.hpp"
#include "common/one_line.hpp"
#include "common/list_dir.hpp"
#include "metrics/csv.hpp"
#include "output/frame.hpp"

namespace tvvr::serve {

namespace {
// The step of "frame_NNNN.png" / "frame_NNNN.exr" (4 to 9 digits), or -1.
int frame_step(const std::string& name, std::string& ext) {
    if (!name.starts_with("frame_") || name.size() < 6 + 4 + 4) return -1;
    ext = name.substr(name.size() - 4);
    if (ext != ".png" && ext != ".exr") return -1;
    const std::string_view digits(name.data() + 6, name.size() - 6 - 4);
    if (digits.size() < 4 || digits.size() > 9) return -1;
    int v = 0;
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), v);
    if (ec != std::errc{} || end != digits.data() + digits.size() || digits.front() == '-' || digits.front() == '+') return -1;
    return v;
}

// A PNG's width and height from its signature and IHDR chunk (the first 24 bytes); left as they
// are when the bytes are not a PNG's.
void png_size(const std::string& head, int& width, int& height) {
    static constexpr unsigned char signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (head.size() < 24 || std::memcmp(head.data(), signature, 8) != 0 || head.compare(12, 4, "IHDR") != 0) return;
    auto be32 = [&](std::size_t at) {
        std::uint32_t v = 0;
        for (std::size_t i = 0; i < 4; ++i) v = (v << 8) | static_cast<unsigned char>(head[at + i]);
        return v;
    };
    const std::uint32_t w = be32(16), h = be32(20);
    if (w == 0 || h == 0 || w > 0x7fffffff || h > 0x7fffffff) return;
    width = static_cast<int>(w);
    height = static_cast<int>(h);
}

// The metrics CSV is a control file, not volume data: metrics::read_frames_csv reads it through
// common/read_file.hpp, which refuses a FIFO, a device or a directory at once and reads at most
// csv_limit_bytes + 1 bytes, so a file that grows after its check cannot run past the limit.
metrics::run_log read_metrics_file(const std::filesystem::path& file) {
    return metrics::read_frames_csv(file);
}
}  // namespace

frame_store load_finished_run(const std::filesystem::path& dir, std::filesystem::path metrics_csv, std::size_t cache_bytes,
                              std::size_t frame_file_limit) {
    std::error_code ec;
    if (!std::filesystem::is_directory(dir, ec)) throw tvvr::error(one_line(dir.string()) + ": not a directory");
    run_info info;
    info.frames_dir = dir;
    info.finished = true;
    std::set<int> files;
    // readdir, not std::filesystem::directory_iterator (common/list_dir.hpp).
    const bool listed = for_each_name(dir, [&](std::string_view name) {
        std::string ext;
        const int step = frame_step(std::string(name), ext);
        if (step < 0) return;
        // lstat: a link is never listed (and never read: frame_dir opens with O_NOFOLLOW).
        std::error_code not_regular;
        if (!std::filesystem::is_regular_file(std::filesystem::symlink_status(dir / name, not_regular))) return;
        files.insert(step);
        (ext == ".png" ? info.png_files : info.exr_files) = true;
    });
    if (!listed) throw tvvr::error(dir.string() + ": cannot list the directory: " + std::strerror(errno));

    if (metrics_csv.empty() && std::filesystem::is_regular_file(std::filesystem::symlink_status(dir / "metrics.csv", ec)))
        metrics_csv = dir / "metrics.csv";
    std::vector<metrics::frame_record> rows;
    bool written = true;
    if (!metrics_csv.empty()) {
        const metrics::run_log log = read_metrics_file(metrics_csv);
        rows = log.frames;
        written = log.frames_written;
        std::stable_sort(rows.begin(), rows.end(), [&](const auto& a, const auto& b) {
            return metrics::appears(a, log) < metrics::appears(b, log);
        });
    }
    if (files.empty() && rows.empty())
        throw tvvr::error(dir.string() + ": no frames (frame_NNNN.png or .exr) and no metrics CSV to show");
    info.frames_written = written;
    // The frames' size, from the first frame file: a PNG's header (24 bytes, nothing decoded),
    // else the EXR read. A frame that does not read leaves it 0; its own request then answers
    // the error.
    frame_dir frames(dir, frame_file_limit);
    if (!files.empty()) {
        const int first = *files.begin();
        try {
            const auto head = info.png_files ? frames.read_prefix(output::frame_name(first, output::format::png), 24) : std::nullopt;
            if (head) {
                png_size(*head, info.width, info.height);
            } else {
                frames.with_path(output::frame_name(first, output::format::exr), [&](const std::filesystem::path& file) {
                    const auto exr = output::read_exr(file);
                    info.width = exr.image.width;
                    info.height = exr.image.height;
                });
            }
        } catch (const tvvr::error&) {
        } catch (const std::bad_alloc&) {
        }
    }
    for (const auto& r : rows) info.groups = std::max(info.groups, r.group + 1);
    std::set<int> all = files;
    for (const auto& r : rows) all.insert(r.step);
    info.frames_total = static_cast<int>(all.size());
    info.settings = {{"directory", dir.string()},
                     {"frames", std::to_string(info.frames_total)},
                     {"L (groups seen)", std::to_string(info.groups)},
                     {"metrics", metrics_csv.empty() ? std::string("none") : metrics_csv.string()}};
    frame_store store(std::move(info), cache_bytes, frame_file_limit);
    store.add_rows(rows);
    for (int s : files) store.add_step(s);
    store.finish();
    return store;
}

}  // namespace tvvr::serve
