// Reading a finished run's directory for tvvr view (see finished_run.hpp).
#include "serve/finished_run.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <set>

#include "common/error.hpp"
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
}  // namespace

frame_store load_finished_run(const std::filesystem::path& dir, std::filesystem::path metrics_csv, std::size_t cache_bytes) {
    std::error_code ec;
    if (!std::filesystem::is_directory(dir, ec)) throw tvvr::error(dir.string() + ": not a directory");
    run_info info;
    info.frames_dir = dir;
    info.finished = true;
    std::set<int> files;
    // readdir, not std::filesystem::directory_iterator (common/list_dir.hpp).
    const bool listed = for_each_name(dir, [&](std::string_view name) {
        std::string ext;
        const int step = frame_step(std::string(name), ext);
        if (step < 0) return;
        std::error_code not_regular;
        if (!std::filesystem::is_regular_file(dir / name, not_regular)) return;
        files.insert(step);
        (ext == ".png" ? info.png_files : info.exr_files) = true;
    });
    if (!listed) throw tvvr::error(dir.string() + ": cannot list the directory: " + std::strerror(errno));

    if (metrics_csv.empty() && std::filesystem::is_regular_file(dir / "metrics.csv", ec)) metrics_csv = dir / "metrics.csv";
    std::vector<metrics::frame_record> rows;
    bool written = true;
    if (!metrics_csv.empty()) {
        const metrics::run_log log = metrics::read_frames_csv(metrics_csv);
        rows = log.frames;
        written = log.frames_written;
        std::stable_sort(rows.begin(), rows.end(), [&](const auto& a, const auto& b) {
            return metrics::appears(a, log) < metrics::appears(b, log);
        });
    }
    if (files.empty() && rows.empty())
        throw tvvr::error(dir.string() + ": no frames (frame_NNNN.png or .exr) and no metrics CSV to show");
    info.frames_written = written;
    // The frames' size, from the first frame file (a PNG where there is one: the cheaper read).
    // A frame that does not read leaves it 0; its own request then answers the error.
    if (!files.empty()) {
        const int first = *files.begin();
        try {
            const auto png = dir / output::frame_name(first, output::format::png);
            if (info.png_files && std::filesystem::is_regular_file(png, ec)) {
                const auto px = output::read_png(png);
                info.width = px.width;
                info.height = px.height;
            } else {
                const auto exr = output::read_exr(dir / output::frame_name(first, output::format::exr));
                info.width = exr.image.width;
                info.height = exr.image.height;
            }
        } catch (const tvvr::error&) {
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
    frame_store store(std::move(info), cache_bytes);
    store.add_rows(rows);
    for (int s : files) store.add_step(s);
    store.finish();
    return store;
}

}  // namespace tvvr::serve
