// ParaView collections: .pvd (XML, pugixml) and .vti.series (JSON, nlohmann::json). Each names
// files with a time; the steps are those files in the order of their times.
#include <pugixml.hpp>

#include <algorithm>
#include <fstream>
#include <cmath>
#include <set>

#include <nlohmann/json.hpp>

#include "common/error.hpp"
#include "common/parse_json.hpp"
#include "common/regular_file.hpp"
#include "volume/reader.hpp"
#include "volume/xml.hpp"

namespace tvvr {
namespace fs = std::filesystem;
namespace {

struct entry {
    fs::path file;
    double time;
};

// A collection lists file names and times: 64 MiB is hundreds of thousands of steps. A larger
// file is refused before it is read into memory (load_file read any size).
constexpr std::uint64_t max_collection_bytes = std::uint64_t{64} << 20;

std::string read_collection(const fs::path& path) {
    const std::uint64_t size = file_size_of(path);
    if (size > max_collection_bytes)
        throw error(path.string() + ": " + std::to_string(size) + " bytes, more than the limit of " +
                    std::to_string(max_collection_bytes) + " for a collection file");
    std::ifstream in(path, std::ios::binary);
    if (!in) throw error(path.string() + ": cannot open");
    std::string text(static_cast<std::size_t>(size), '\0');
    in.read(text.data(), static_cast<std::streamsize>(size));
    if (in.bad()) throw error(path.string() + ": cannot read");
    text.resize(static_cast<std::size_t>(in.gcount()));
    return text;
}

// A time must be finite: NaN would break the order, infinity the time column and labels.
double finite_time(double t, const fs::path& path, const std::string& file, const std::string& text) {
    if (!std::isfinite(t)) throw error(path.string() + ": " + file + ": time '" + text + "' is not finite");
    return t;
}

std::vector<entry> read_pvd(const fs::path& path) {
    pugi::xml_document doc;
    load_xml(doc, read_collection(path), path.string());
    const auto c = doc.child("VTKFile").child("Collection");
    if (!c) throw error(path.string() + ": not a ParaView collection (no VTKFile/Collection)");
    std::vector<entry> out;
    std::set<std::string> parts;
    for (auto d : c.children("DataSet")) {
        const auto file = d.attribute("file");
        if (!file || std::string_view(file.as_string()).empty())
            throw error(path.string() + ": a DataSet without a file");
        if (d.attribute("part")) parts.insert(d.attribute("part").as_string());
        const char* t = d.attribute("timestep").as_string("");
        char* end = nullptr;
        const double time = std::strtod(t, &end);
        if (*t == '\0' || *end != '\0')
            throw error(path.string() + ": DataSet " + file.as_string() + ": timestep '" + t + "' is not a number");
        out.push_back({file.as_string(), finite_time(time, path, file.as_string(), t)});
    }
    if (parts.size() > 1)
        throw error(path.string() + ": has " + std::to_string(parts.size()) + " parts per time (one volume per time is read)");
    return out;
}

std::vector<entry> read_series_json(const fs::path& path) {
    // Depth-limited, as every JSON tvvr reads (common/parse_json.hpp).
    const auto j = parse_json(read_collection(path), path.string());
    if (!j.is_object()) throw error(path.string() + ": not valid JSON (not an object)");
    if (!j.contains("files") || !j["files"].is_array()) throw error(path.string() + ": no \"files\" array");
    std::vector<entry> out;
    for (const auto& f : j["files"]) {
        if (!f.is_object() || !f.contains("name") || !f["name"].is_string())
            throw error(path.string() + ": a file entry without a \"name\"");
        if (!f.contains("time") || !f["time"].is_number())
            throw error(path.string() + ": " + f["name"].get<std::string>() + ": \"time\" is missing or not a number");
        const double t = f["time"].get<double>();
        out.push_back({f["name"].get<std::string>(), finite_time(t, path, f["name"].get<std::string>(), f["time"].dump())});
    }
    return out;
}

}  // namespace

std::vector<described> describe_collection(const fs::path& path, const raw_options& opt) {
    require_regular_file(path, "a collection file");
    std::vector<entry> list = path.extension() == ".pvd" ? read_pvd(path) : read_series_json(path);
    if (list.empty()) throw error(path.string() + ": the collection names no files");
    std::stable_sort(list.begin(), list.end(), [](const entry& a, const entry& b) { return a.time < b.time; });
    for (std::size_t i = 1; i < list.size(); ++i)
        if (list[i].time == list[i - 1].time)
            throw error(path.string() + ": two files have the time " + std::to_string(list[i].time) + " (" +
                        list[i - 1].file.string() + ", " + list[i].file.string() + ")");
    std::vector<described> out;
    for (const auto& e : list) {
        const fs::path f = e.file.is_absolute() ? e.file : path.parent_path() / e.file;
        if (f.extension() != ".vti")
            throw error(path.string() + ": names " + e.file.string() + " (only .vti files are read from a collection)");
        described d;
        try {
            std::error_code ec;
            if (!fs::exists(f, ec)) throw error(path.string() + ": names " + e.file.string() + ", which does not exist");
            d = describe_vti(f, opt);
        } catch (const usage_error&) {
            throw;
        } catch (const error& x) {
            // --on-error skip: a file still being written (cut short) is left out, said once.
            if (!opt.skip_unreadable) throw;
            d = {};
            d.file.source = f;
            d.unreadable = x.what();
            out.push_back(std::move(d));
            continue;
        }
        d.file.time = e.time;
        d.format = (path.extension() == ".pvd" ? "ParaView .pvd of " : "ParaView .series of ") + d.format;
        out.push_back(std::move(d));
    }
    return out;
}

}  // namespace tvvr
