// The output directory's manifest, and the decision what a run does with the frames it finds.
#include "pipeline/manifest.hpp"

#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iterator>
#include <string_view>
#include <regex>
#include <system_error>

#include <nlohmann/json.hpp>

#include "common/error.hpp"
#include "common/list_dir.hpp"
#include "common/parse_json.hpp"
#include "common/read_file.hpp"
#include "common/version.hpp"
#include "common/write_file.hpp"
#include "output/frame.hpp"
#include "render/camera_path.hpp"
#include "render/transfer_function.hpp"

namespace tvvr::pipeline {
namespace {

// The shortest text that reads back as the same double.
std::string num(double v) {
    char b[40];
    const auto r = std::to_chars(b, b + sizeof b, v);
    return std::string(b, r.ptr);
}

std::string vec(const std::array<double, 3>& v) { return num(v[0]) + "," + num(v[1]) + "," + num(v[2]); }

// FNV-1a, 64 bits: an identity, not a defence against a forger.
struct digest {
    std::uint64_t h = 0xcbf29ce484222325ull;
    void add(std::string_view s) {
        for (unsigned char c : s) {
            h ^= c;
            h *= 0x100000001b3ull;
        }
        h ^= 0xff;  // a separator, so "ab"+"c" differs from "a"+"bc"
        h *= 0x100000001b3ull;
    }
    void add(std::uint64_t v) { add(std::to_string(v)); }
    std::string hex() const {
        char b[20];
        std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(h));
        return b;
    }
};

void add_file_identity(digest& d, const std::filesystem::path& p) {
    d.add(p.filename().string());
    struct stat st {};
    if (::stat(p.c_str(), &st) == 0) {
        d.add(static_cast<std::uint64_t>(st.st_size));
        d.add(static_cast<std::uint64_t>(st.st_mtim.tv_sec) * 1000000000ull + static_cast<std::uint64_t>(st.st_mtim.tv_nsec));
    }
}

// A small file's content as a digest; empty when it cannot be read (the run fails on it later).
std::string content_digest(const std::filesystem::path& p) {
    // Only a regular file within the limit the run reads it with (common/read_file.hpp); the run
    // refuses anything else when it loads it.
    try {
        digest d;
        d.add(read_control_file(p, json_limit_bytes, "a JSON file"));
        return d.hex();
    } catch (const error&) {
        return "";
    }
}

// A frame of any run, or a temporary of one (common/write_file.hpp: ".NAME.XXXXXX.tmp", or the
// fixed ".NAME.tmp" of older versions).
bool is_frame_name(const std::string& n) {
    static const std::regex frame(R"(^frame_[0-9]+\.(exr|png)$)");
    static const std::regex tmp(R"(^\.frame_[0-9]+\.(exr|png)(\.[A-Za-z0-9]{6})?\.tmp$)");
    return std::regex_match(n, frame) || std::regex_match(n, tmp);
}

bool writes_exr(std::string_view format) { return format == "exr" || format == "both"; }
bool writes_png(std::string_view format) { return format == "png" || format == "both"; }

std::string what_made(const std::string& field) {
    // Field names are the options' names where there is one.
    return field;
}

}  // namespace

const std::string* run_manifest::get(const std::string& name) const {
    for (const auto& [k, v] : fields)
        if (k == name) return &v;
    return nullptr;
}

void run_manifest::set(const std::string& name, std::string value) {
    for (auto& [k, v] : fields)
        if (k == name) {
            v = std::move(value);
            return;
        }
    fields.emplace_back(name, std::move(value));
}

run_manifest manifest_of(const series& s, const options& o) {
    run_manifest m;
    auto put = [&m](const std::string& k, std::string v) { m.fields.emplace_back(k, std::move(v)); };
    put("tvvr", tvvr::version);
    put("series.steps", std::to_string(s.size()));
    put("series.dims", std::to_string(s.dims.x) + "x" + std::to_string(s.dims.y) + "x" + std::to_string(s.dims.z));
    put("series.type", std::string(scalar_name(s.type)));
    put("series.spacing", vec(s.spacing));
    put("series.origin", vec(s.origin));
    put("series.variable", s.variable);
    {
        digest d;
        for (const auto& st : s.steps) {
            add_file_identity(d, st.source);
            if (st.data != st.source) add_file_identity(d, st.data);
            d.add(st.offset);
            d.add(st.length);
            d.add(step_variable(st));
            d.add(static_cast<std::uint64_t>(step_time_index(st) + 1));
            d.add(static_cast<std::uint64_t>(st.component + 1));
        }
        put("series.files", d.hex());
    }
    const camera_params& c = o.view.camera;
    put("image", std::to_string(c.width) + "x" + std::to_string(c.height));
    put("azimuth", num(c.azimuth_deg));
    put("elevation", num(c.elevation_deg));
    put("distance", num(c.distance));
    put("fov", num(c.fov_deg));
    put("ortho", c.ortho ? "on" : "off");
    put("orbit", num(c.orbit_deg_per_frame));
    put("focus", c.focus ? vec(*c.focus) : "centre");
    put("up", vec(c.up));
    put("roll", num(c.roll_deg));
    put("zoom", num(c.zoom));
    put("camera-path", o.view.camera_path.empty() ? "" : o.view.camera_path.string() + " " + content_digest(o.view.camera_path));
    if (!o.view.camera_path.empty()) {
        // The colour-map files its keyframes name, found as the run finds them: a changed map
        // changes pixels although the path file did not change. make_plan has loaded the path
        // already; one that cannot be read has no maps.
        digest d;
        try {
            const render::camera_path path = render::load_camera_path(o.view.camera_path.string());
            const auto presets = render::preset_names();
            for (const auto& key : path.keys) {
                if (!key.tf) continue;
                d.add(*key.tf);
                if (std::find(presets.begin(), presets.end(), *key.tf) != presets.end()) continue;
                d.add(content_digest(render::keyframe_tf_source(o.view.camera_path, *key.tf)));
            }
        } catch (const tvvr::error&) {
        }
        put("camera-path.tfs", d.hex());
    }
    {
        const std::string& tf = o.view.transfer_function.preset_or_path;
        const auto presets = render::preset_names();
        const bool preset = std::find(presets.begin(), presets.end(), tf) != presets.end();
        put("tf", preset ? tf : tf + " " + content_digest(tf));
    }
    put("tf-name", o.view.transfer_function.name);
    {
        // The look's options change pixels; recorded only where set, so a run without them
        // writes the manifest it wrote before they existed.
        const render::tf_request& rq = o.view.transfer_function;
        if (rq.scale != render::value_scale::linear) put("scale", std::string(name_in(render::value_scale_names, rq.scale)));
        if (rq.nan_color) put("nan-color", vec({(*rq.nan_color)[0], (*rq.nan_color)[1], (*rq.nan_color)[2]}));
        if (rq.nan_opacity) put("nan-opacity", num(*rq.nan_opacity));
        const auto& an = o.output.annotations;
        if (!an.legend_title.empty()) put("legend-title", an.legend_title);
        if (!an.time_format.empty()) put("time-format", an.time_format);
        if (!an.time_units.empty()) put("time-units", an.time_units);
    }
    put("tf-range", o.view.transfer_function.placement == render::tf_placement::data_range ? "data" : "preset");
    put("opacity-scale", num(o.view.transfer_function.opacity_scale));
    put("range", (o.view.range ? num(o.view.range->lo) + "," + num(o.view.range->hi) : std::string("from the data")) +
                     (o.view.range_scope == range_mode::per_step ? " per-step" : ""));
    put("step", num(o.view.render.step_voxels));
    put("shading", o.view.render.shaded ? "on" : "off");
    put("sampling", std::string(name_in(render::sampling_names, render::sampling_of(o.view.render))));
    put("ert", num(o.view.render.ert));
    put("compositor", std::string(name_in(composite::strategy_names, o.flow.compositor)));
    put("format", std::string(name_in(frame_format_names, o.output.format)));
    put("background", num(o.output.background[0]) + "," + num(o.output.background[1]) + "," + num(o.output.background[2]));
    {
        const auto& a = o.output.annotations;
        std::string list;
        for (const auto& [on, name] : {std::pair{a.time, "time"}, {a.legend, "legend"}, {a.outline, "outline"}, {a.axes, "axes"}})
            if (on) list += (list.empty() ? "" : ",") + std::string(name);
        put("annotate", list.empty() ? "none" : list);
        put("title", a.title);
    }
    put("steps", o.steps ? std::to_string(o.steps->first) + ":" + (o.steps->last < 0 ? std::string("last") : std::to_string(o.steps->last)) +
                               ":" + std::to_string(o.steps->stride)
                         : std::string("all"));
    put("frames", o.frames == 0 ? std::string("one per step") : std::to_string(o.frames));
    put("time-interpolation", std::string(name_in(time_interpolation_names, o.interpolation)));
    put("P", std::to_string(o.flow.processors));
    put("L", o.flow.partitions > 0 ? std::to_string(o.flow.partitions) : "auto");
    return m;
}

std::optional<std::string> manifest_difference(const run_manifest& there, const run_manifest& here,
                                               const std::vector<std::string>& ignore) {
    auto ignored = [&](const std::string& k) { return std::find(ignore.begin(), ignore.end(), k) != ignore.end(); };
    auto shown = [](const std::string* v) { return v ? (v->empty() ? std::string("(none)") : *v) : std::string("(not recorded)"); };
    for (const auto& [k, v] : here.fields) {
        if (ignored(k)) continue;
        const std::string* t = there.get(k);
        if (!t || *t != v) return what_made(k) + " " + shown(t) + " there, " + shown(&v) + " here";
    }
    for (const auto& [k, v] : there.fields)
        if (!ignored(k) && !here.get(k)) return what_made(k) + " " + shown(&v) + " there, (not recorded) here";
    return std::nullopt;
}

output_dir_state inspect_output_dir(const std::filesystem::path& dir) {
    output_dir_state st;
    std::error_code ec;
    if (!std::filesystem::is_directory(dir, ec)) return st;
    st.exists = true;
    (void)for_each_name(dir, [&](std::string_view n) { st.frames += is_frame_name(std::string(n)) ? 1 : 0; });
    const auto file = dir / manifest_file_name;
    if (!std::filesystem::exists(std::filesystem::symlink_status(file, ec))) return st;
    try {
        // Bounded, and a FIFO or a device refused at once: a manifest is another run's file and
        // may be anything (common/read_file.hpp).
        const nlohmann::json j = parse_json(read_control_file(file, manifest_limit_bytes, "a tvvr run manifest"), file.string());
        if (!j.is_object()) throw error(file.string() + ": not a tvvr run manifest (expected a JSON object)");
        run_manifest m;
        for (const auto& [k, v] : j.items()) {
            if (!v.is_string()) throw error(file.string() + ": not a tvvr run manifest (\"" + k + "\" is not a string)");
            m.fields.emplace_back(k, v.get<std::string>());
        }
        if (!m.get("tvvr")) throw error(file.string() + ": not a tvvr run manifest (no \"tvvr\" field)");
        st.manifest = std::move(m);
    } catch (const error& e) {
        st.manifest_error = e.what();
    }
    return st;
}

void write_manifest(const std::filesystem::path& dir, const run_manifest& m) {
    nlohmann::ordered_json j = nlohmann::ordered_json::object();
    for (const auto& [k, v] : m.fields) j[k] = v;
    replace_file(dir / manifest_file_name, j.dump(2) + "\n");
}

bool frame_names::holds(std::string_view name) const {
    if (std::binary_search(listed.begin(), listed.end(), name)) return true;
    // frame_<digits>.<ext> with exactly the digits frame_name writes for a step below steps_below.
    if (!name.starts_with("frame_")) return false;
    const std::size_t dot = name.rfind('.');
    if (dot == std::string_view::npos) return false;
    const std::string_view ext = name.substr(dot + 1);
    if (!((ext == "exr" && exr) || (ext == "png" && png))) return false;
    int step = -1;
    const char* first = name.data() + 6;
    const auto [end, ec] = std::from_chars(first, name.data() + dot, step);
    if (ec != std::errc() || end != name.data() + dot || step < 0 || step >= steps_below) return false;
    return output::frame_name(step, ext == "exr" ? output::format::exr : output::format::png) == name;
}

int clear_frames(const std::filesystem::path& dir, const frame_names& names) {
    // ".frame_0002.png.tmp" or ".frame_0002.png.Ab3xY9.tmp": a temporary of frame_0002.png.
    auto temporary_of_held = [&](std::string_view n) {
        if (n.size() < 6 || n[0] != '.' || !n.ends_with(".tmp")) return false;
        const std::string_view inner = n.substr(1, n.size() - 5);
        if (names.holds(inner)) return true;
        if (inner.size() <= 7 || inner[inner.size() - 7] != '.') return false;
        const std::string_view head = inner.substr(0, inner.size() - 7);
        return names.holds(head) && is_temporary_of(n, head);
    };
    std::vector<std::filesystem::path> doomed;
    if (!for_each_name(dir, [&](std::string_view n) {
            if (names.holds(n) || temporary_of_held(n)) doomed.push_back(dir / n);
        }))
        throw error(dir.string() + ": cannot list the output directory: " + std::strerror(errno));
    int removed = 0;
    // unlink, not remove: a link under a frame's name goes itself, whatever it points to; a
    // directory under such a name is not tvvr's and stays (the run then fails on it, naming it).
    for (const auto& p : doomed) {
        if (::unlink(p.c_str()) == 0) ++removed;
        else if (errno != ENOENT && errno != EISDIR)
            throw error(p.string() + ": cannot remove (--overwrite): " + std::strerror(errno));
    }
    const auto manifest = dir / manifest_file_name;
    if (::unlink(manifest.c_str()) != 0 && errno != ENOENT)
        throw error(manifest.string() + ": cannot remove (--overwrite): " + std::strerror(errno));
    return removed;
}

output_dir_lock::output_dir_lock(const std::filesystem::path& dir) : file_(dir / lock_file_name) {
    const std::string shown = dir.string();
    for (int attempt = 0;; ++attempt) {
        // O_NOFOLLOW: a link planted under the name is refused, never opened (nor truncated).
        fd_ = ::open(file_.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC, 0644);
        if (fd_ < 0) throw error(file_.string() + ": cannot create the output directory's lock file: " + std::strerror(errno));
        struct stat st {};
        if (::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode) || st.st_nlink != 1) {
            ::close(fd_);
            throw error(file_.string() + ": not tvvr's lock file (not a regular file, or a hard link); remove it if no tvvr run uses " +
                        shown);
        }
        if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
            const int e = errno;
            if (e != EWOULDBLOCK) {
                ::close(fd_);
                throw error(file_.string() + ": cannot lock the output directory: " + std::strerror(e));
            }
            // The holder writes its pid just after it takes the lock: wait a moment for it.
            char buf[32] = {};
            ssize_t n = 0;
            for (int i = 0; i < 50 && (n = ::pread(fd_, buf, sizeof buf - 1, 0)) <= 0; ++i) {
                const timespec pause{0, 2000000};  // 2 ms
                ::nanosleep(&pause, nullptr);
            }
            ::close(fd_);
            long pid = 0;
            const bool known = n > 0 && std::sscanf(buf, "%ld", &pid) == 1 && pid > 0;
            throw error(shown + ": in use by another tvvr run (" + (known ? "pid " + std::to_string(pid) : std::string("pid unknown")) +
                        "); wait for it to end, or give another -o");
        }
        // A run that ended meanwhile removed the file we opened: the lock must be on the file
        // under the name, or a third run could take another at the same time.
        struct stat now {};
        if (::stat(file_.c_str(), &now) == 0 && now.st_dev == st.st_dev && now.st_ino == st.st_ino) break;
        ::close(fd_);
        if (attempt == 16) throw error(file_.string() + ": cannot lock the output directory: its lock file keeps changing");
    }
    const std::string pid = std::to_string(::getpid()) + "\n";
    if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
        const int e = errno;
        ::unlink(file_.c_str());
        ::close(fd_);
        throw error(file_.string() + ": cannot write the output directory's lock file: " + std::strerror(e));
    }
}

output_dir_lock::~output_dir_lock() {
    // Removed while still locked, so that no other run takes a lock on a file about to go.
    ::unlink(file_.c_str());
    ::close(fd_);
}

void drop_manifest_without_frames(const std::filesystem::path& dir) {
    const output_dir_state st = inspect_output_dir(dir);
    if (!st.exists || st.frames > 0) return;
    std::error_code ec;
    std::filesystem::remove(dir / manifest_file_name, ec);
}

output_decision decide_output(const series& s, const options& o, existing_frames mode) {
    output_decision d;
    if (!o.output.write_frames) return d;
    const bool resume = mode == existing_frames::resume || mode == existing_frames::resume_or_overwrite;
    const bool overwrite = mode == existing_frames::overwrite || mode == existing_frames::resume_or_overwrite;
    const output_dir_state st = inspect_output_dir(o.output.out_dir);
    const std::string dir = o.output.out_dir.string();
    const run_manifest here = manifest_of(s, o);
    auto all_steps = [&] {  // the timeline's frames this run would render
        std::vector<int> v;
        if (o.only_frames.empty())
            for (int i = 0; i < make_timeline(s, o.steps, o.frames, o.interpolation).size(); ++i) v.push_back(i);
        else
            v = o.only_frames;
        return v;
    };
    // What --overwrite removes: the names this run writes, and those the manifest there lists
    // (its steps in its format), never any other file.
    auto doomed = [&] {
        frame_names names;
        const std::string_view format = name_in(frame_format_names, o.output.format);
        for (const int step : all_steps()) {
            if (writes_exr(format)) names.listed.push_back(output::frame_name(step, output::format::exr));
            if (writes_png(format)) names.listed.push_back(output::frame_name(step, output::format::png));
        }
        std::sort(names.listed.begin(), names.listed.end());
        if (st.manifest) {
            const std::string* steps = st.manifest->get("series.steps");
            const std::string* there = st.manifest->get("format");
            int n = 0;
            if (steps && there && std::sscanf(steps->c_str(), "%d", &n) == 1 && n > 0) {
                names.steps_below = n;
                names.exr = writes_exr(*there);
                names.png = writes_png(*there);
            }
        }
        return names;
    };
    if (st.frames == 0) {
        // Nothing of an earlier run's frames: a manifest alone (a run that failed before its
        // first frame) is replaced.
        if (resume) d.frames = all_steps();
        d.clear = st.exists && (st.manifest || !st.manifest_error.empty());
        if (d.clear) d.doomed = doomed();
        return d;
    }
    std::optional<std::string> differs;
    if (!st.manifest_error.empty()) {
        differs = st.manifest_error;
    } else if (!st.manifest) {
        differs = "no " + std::string(manifest_file_name) + " says what made them";
    } else if (resume) {
        // Every field that changes pixels counts; another version may sample differently. P and
        // L are recorded but not compared: another partitioning composites the same samples in
        // another order (equal within float rounding, docs/pipeline.md), so a batch job restarted
        // on a node with another core count keeps its frames.
        differs = manifest_difference(*st.manifest, here, {"P", "L"});
    } else {
        // Rendering again over the same run's frames replaces each with the same picture.
        differs = manifest_difference(*st.manifest, here, {"tvvr", "P", "L"});
    }
    if (!differs) {
        if (resume) {
            d.resuming = true;
            for (int frame : all_steps()) {
                // A frame kept is the run's own file: a link in its place (to a frame of another
                // run, or to anything else) is rendered again, and the rename replaces the link.
                auto valid = [&](output::format f) {
                    const std::filesystem::path file = o.output.out_dir / output::frame_name(frame, f);
                    std::error_code ec;
                    return std::filesystem::is_regular_file(std::filesystem::symlink_status(file, ec)) && output::is_valid_frame(file);
                };
                const bool done = (o.output.format == frame_format::png || o.output.format == frame_format::none || valid(output::format::exr)) &&
                                  (o.output.format == frame_format::exr || o.output.format == frame_format::none || valid(output::format::png));
                if (done) ++d.kept;
                else d.frames.push_back(frame);
            }
        }
        return d;
    }
    if (overwrite) {
        d.clear = true;
        d.doomed = doomed();
        if (resume) d.frames = all_steps();
        return d;
    }
    if (resume)
        throw error(dir + ": --resume: its " + std::to_string(st.frames) + " frames are of another run (" + *differs +
                    "); give --overwrite to replace them, or another -o");
    throw error(dir + ": holds " + std::to_string(st.frames) + " frames of another run (" + *differs +
                "); give --overwrite to replace them, or another -o");
}

}  // namespace tvvr::pipeline
