// The live view's rows and frames, and their JSON (see frame_store.hpp).
#include "serve/frame_store.hpp"

#include <cmath>

#include <nlohmann/json.hpp>

#include "common/error.hpp"
#include "common/one_line.hpp"
#include "metrics/csv.hpp"
#include "output/frame.hpp"

namespace tvvr::serve {

frame_store::frame_store(run_info info, std::size_t cache_bytes, std::size_t frame_file_limit)
    : info_(std::move(info)), dir_(info_.frames_dir, frame_file_limit), cache_limit_(cache_bytes) {}

void frame_store::add_rows(const std::vector<metrics::frame_record>& rows) {
    // Keyed by the frame's number on the timeline (its file's, frame_NNNN), not its series step:
    // with --frames or --steps several frames show one step, and frame N is not step N.
    for (const auto& r : rows) {
        if (auto it = index_.find(r.frame); it != index_.end()) {
            rows_[it->second] = r;
            has_row_[it->second] = true;
            continue;
        }
        index_[r.frame] = order_.size();
        order_.push_back(r.frame);
        rows_.push_back(r);
        has_row_.push_back(true);
    }
}

void frame_store::add_step(int step) {
    if (index_.count(step)) return;
    index_[step] = order_.size();
    order_.push_back(step);
    rows_.emplace_back();
    has_row_.push_back(false);
}

void frame_store::put_png(int step, png_bytes png) {
    pushed_latest_ = step;
    for (auto it = cache_.begin(); it != cache_.end(); ++it)
        if (it->first == step) {
            cache_used_ -= it->second->size();
            cache_.erase(it);
            break;
        }
    cache_used_ += png->size();
    cache_.emplace_front(step, std::move(png));
    // The newest always stays, even when it alone exceeds the limit.
    while (cache_.size() > 1 && cache_used_ > cache_limit_) {
        cache_used_ -= cache_.back().second->size();
        cache_.pop_back();
    }
}

int frame_store::latest_step() const {
    if (pushed_latest_ >= 0) return pushed_latest_;
    return order_.empty() ? -1 : order_.back();
}

png_bytes frame_store::png(int step) {
    if (!done(step)) return {};
    for (const auto& [s, bytes] : cache_)
        if (s == step) return bytes;
    // The name is made from the number of a frame done, never from the URL's text.
    if (dir_.empty()) return {};
    if (info_.png_files) {
        if (auto bytes = dir_.read(output::frame_name(step, output::format::png)))
            return std::make_shared<const std::string>(std::move(*bytes));
    }
    if (info_.exr_files) {
        const std::string name = output::frame_name(step, output::format::exr);
        const std::string shown = one_line((dir_.path() / name).string());
        std::vector<std::byte> bytes;
        const bool found = dir_.with_path(name, [&](const std::filesystem::path& file) {
            try {
                bytes = output::encode_png(output::read_exr(file).image, info_.background);
            } catch (const std::bad_alloc&) {
                throw tvvr::error(shown + ": not enough memory for converting the EXR frame");
            } catch (const tvvr::error& e) {
                // read_exr names the descriptor's path; the user knows the file by its name.
                std::string what = e.what();
                if (what.starts_with(file.string())) what = shown + what.substr(file.string().size());
                throw tvvr::error(what);
            }
        });
        if (!found) return {};
        auto png = std::make_shared<const std::string>(reinterpret_cast<const char*>(bytes.data()), bytes.size());
        const int keep = pushed_latest_;
        put_png(step, png);
        pushed_latest_ = keep;  // a frame read back is not the newest frame
        return png;
    }
    return {};
}

namespace {
nlohmann::json row_array(const metrics::frame_record& r, bool has_row, bool frames_written, int step) {
    nlohmann::json a = nlohmann::json::array();
    a.push_back(step);
    if (!has_row) return a;  // a frame file without metrics
    a.push_back(r.group);
    metrics::run_log kind;
    kind.frames_written = frames_written;
    for (double t : metrics::frame_csv_times(r, kind)) {
        if (std::isnan(t)) a.push_back(nullptr);
        else a.push_back(t);
    }
    // After the times, as the CSV appends it: when the group decoded its bricks (null: nothing decoded).
    if (std::isnan(r.decode_end)) a.push_back(nullptr);
    else a.push_back(r.decode_end);
    return a;
}
}  // namespace

std::string frame_store::run_json() const {
    nlohmann::json j;
    nlohmann::json settings = nlohmann::json::array();
    for (const auto& [k, v] : info_.settings) settings.push_back({k, v});
    j["settings"] = settings;
    j["groups"] = info_.groups;
    j["frames_total"] = info_.frames_total;
    j["frames_done"] = frames_done();
    j["width"] = info_.width;
    j["height"] = info_.height;
    j["finished"] = finished_;
    j["latest"] = latest_step();
    return j.dump();
}

std::string frame_store::rows_json(std::size_t from) const {
    nlohmann::json rows = nlohmann::json::array();
    for (std::size_t i = from; i < order_.size(); ++i)
        rows.push_back(row_array(rows_[i], has_row_[i], info_.frames_written, order_[i]));
    return rows.dump();
}

std::string frame_store::frames_json(std::size_t from) const {
    nlohmann::json j;
    nlohmann::json cols = nlohmann::json::array();
    for (auto c : metrics::frame_csv_columns()) cols.push_back(std::string(c));
    j["columns"] = cols;
    j["from"] = std::min(from, order_.size());
    j["frames_done"] = frames_done();
    j["frames_total"] = info_.frames_total;
    j["finished"] = finished_;
    j["latest"] = latest_step();
    j["rows"] = nlohmann::json::parse(rows_json(from));
    return j.dump();
}

}  // namespace tvvr::serve
