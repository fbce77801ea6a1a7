// Bricked store writing and opening, and the box copies that cut a volume into bricks.
#include "volume/bricked.hpp"

#include <bit>
#include <cstring>
#include <fstream>

#include <nlohmann/json.hpp>

#include "common/error.hpp"
#include "volume/series.hpp"

namespace tvvr {
namespace fs = std::filesystem;

bricked_layout make_bricked_layout(dims3 dims, scalar_type type, int n) {
    bricked_layout l;
    l.decomp = decompose(dims, n);
    std::uint64_t at = 0;
    for (int i = 0; i < n; ++i) {
        brick_extent e;
        e.box = l.decomp.data_box(i);
        e.offset = at;
        e.length = static_cast<std::uint64_t>(e.box.count()) * scalar_size(type);
        at = (e.offset + e.length + bricked_alignment - 1) / bricked_alignment * bricked_alignment;
        l.bricks.push_back(e);
    }
    l.step_file_bytes = at;
    return l;
}

namespace {
void check_box(dims3 dims, const box3& b, const char* what) {
    if (b.empty() || !box3::whole(dims).contains(b))
        throw error(std::string(what) + ": box [" + std::to_string(b.lo[0]) + "," + std::to_string(b.lo[1]) + "," +
                    std::to_string(b.lo[2]) + ")-(" + std::to_string(b.hi[0]) + "," + std::to_string(b.hi[1]) + "," +
                    std::to_string(b.hi[2]) + ") is not inside the volume");
}
}  // namespace

std::vector<std::byte> extract_box(std::span<const std::byte> src, dims3 dims, scalar_type type, const box3& box) {
    check_box(dims, box, "extract_box");
    const std::size_t vs = scalar_size(type);
    if (src.size() != static_cast<std::uint64_t>(dims.count()) * vs)
        throw error("extract_box: " + std::to_string(src.size()) + " bytes given for the volume");
    std::vector<std::byte> out(static_cast<std::size_t>(box.count()) * vs);
    const std::size_t row = static_cast<std::size_t>(box.extent(0)) * vs;
    std::size_t o = 0;
    for (std::int64_t z = box.lo[2]; z < box.hi[2]; ++z)
        for (std::int64_t y = box.lo[1]; y < box.hi[1]; ++y) {
            const auto i = static_cast<std::size_t>((z * dims.y + y) * dims.x + box.lo[0]) * vs;
            std::memcpy(out.data() + o, src.data() + i, row);
            o += row;
        }
    return out;
}

void insert_box(std::span<std::byte> dst, dims3 dims, scalar_type type, std::span<const std::byte> part,
                const box3& part_box, const box3& region) {
    check_box(dims, region, "insert_box");
    if (!part_box.contains(region)) throw error("insert_box: the region is not inside the part");
    const std::size_t vs = scalar_size(type);
    if (part.size() != static_cast<std::uint64_t>(part_box.count()) * vs ||
        dst.size() != static_cast<std::uint64_t>(dims.count()) * vs)
        throw error("insert_box: buffer sizes do not match the boxes");
    const std::size_t row = static_cast<std::size_t>(region.extent(0)) * vs;
    for (std::int64_t z = region.lo[2]; z < region.hi[2]; ++z)
        for (std::int64_t y = region.lo[1]; y < region.hi[1]; ++y) {
            const auto d = static_cast<std::size_t>((z * dims.y + y) * dims.x + region.lo[0]) * vs;
            const auto s = static_cast<std::size_t>(((z - part_box.lo[2]) * part_box.extent(1) + (y - part_box.lo[1])) *
                                                        part_box.extent(0) +
                                                    (region.lo[0] - part_box.lo[0])) * vs;
            std::memcpy(dst.data() + d, part.data() + s, row);
        }
}

namespace {
nlohmann::json box_json(const box3& b) {
    return nlohmann::json{{"lo", b.lo}, {"hi", b.hi}};
}
std::string step_name(int i) {
    char n[32];
    std::snprintf(n, sizeof n, "step_%04d.bricks", i);
    return n;
}
}  // namespace

bricked_layout convert_to_bricked(const series& in, const fs::path& out, int n, value_range range) {
    if constexpr (std::endian::native != std::endian::little)
        throw error("the bricked store is little endian; this machine is not");
    const bricked_layout l = make_bricked_layout(in.dims, in.type, n);
    std::error_code ec;
    fs::create_directories(out, ec);
    if (ec) throw error(out.string() + ": cannot create (" + ec.message() + ")");
    nlohmann::json idx;
    idx["format"] = "tvvr-bricked";
    idx["version"] = 1;
    idx["dims"] = {in.dims.x, in.dims.y, in.dims.z};
    idx["type"] = std::string(scalar_name(in.type));
    idx["spacing"] = in.spacing;
    idx["range"] = {range.lo, range.hi};
    idx["bricks"] = n;
    idx["alignment"] = bricked_alignment;
    idx["step_file_bytes"] = l.step_file_bytes;
    for (const auto& e : l.bricks)
        idx["pieces"].push_back({{"box", box_json(e.box)}, {"offset", e.offset}, {"length", e.length}});
    for (int s = 0; s < in.size(); ++s) {
        const auto vox = read_step(in, s);
        const fs::path p = out / step_name(s);
        std::ofstream f(p, std::ios::binary | std::ios::trunc);
        if (!f) throw error(p.string() + ": cannot create");
        std::uint64_t at = 0;
        static const std::vector<char> zeros(bricked_alignment);
        for (const auto& e : l.bricks) {
            f.write(zeros.data(), static_cast<std::streamsize>(e.offset - at));
            const auto b = extract_box(vox, in.dims, in.type, e.box);
            f.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
            at = e.offset + e.length;
        }
        f.write(zeros.data(), static_cast<std::streamsize>(l.step_file_bytes - at));
        if (!f.flush()) throw error(p.string() + ": write failed");
        idx["steps"].push_back(step_name(s));
    }
    const fs::path ip = out / bricked_index_name;
    std::ofstream f(ip, std::ios::trunc);
    f << idx.dump(1) << "\n";
    if (!f.flush()) throw error(ip.string() + ": write failed");
    return l;
}

series open_bricked_store(const fs::path& index) {
    std::ifstream f(index);
    if (!f) throw error(index.string() + ": cannot open");
    const auto j = nlohmann::json::parse(f, nullptr, false);
    auto bad = [&](const std::string& what) { return error(index.string() + ": " + what); };
    if (j.is_discarded()) throw bad("not valid JSON");
    try {
        if (j.at("format") != "tvvr-bricked" || j.at("version") != 1) throw bad("not a tvvr bricked index (version 1)");
        series s;
        const auto d = j.at("dims");
        s.dims = {d.at(0).get<std::int64_t>(), d.at(1).get<std::int64_t>(), d.at(2).get<std::int64_t>()};
        if (s.dims.x < 1 || s.dims.y < 1 || s.dims.z < 1 || s.dims.x > (1 << 20) || s.dims.y > (1 << 20) ||
            s.dims.z > (1 << 20))
            throw bad("field 'dims' out of range");
        auto t = parse_scalar_type(j.at("type").get<std::string>());
        if (!t) throw bad("field 'type' unknown");
        s.type = *t;
        s.spacing = j.at("spacing").get<std::array<double, 3>>();
        s.header_range = value_range{j.at("range").at(0).get<double>(), j.at("range").at(1).get<double>()};
        // The layout is recomputed from dims and bricks; the stored offsets must agree with it,
        // so a stale index from another decomposition is caught here, not as wrong pixels.
        bricked_layout l = make_bricked_layout(s.dims, s.type, j.at("bricks").get<int>());
        const auto& pieces = j.at("pieces");
        if (pieces.size() != l.bricks.size()) throw bad("field 'pieces' does not match 'bricks'");
        for (std::size_t i = 0; i < l.bricks.size(); ++i)
            if (pieces[i].at("offset").get<std::uint64_t>() != l.bricks[i].offset ||
                pieces[i].at("length").get<std::uint64_t>() != l.bricks[i].length ||
                pieces[i].at("box").at("lo").get<std::array<std::int64_t, 3>>() != l.bricks[i].box.lo ||
                pieces[i].at("box").at("hi").get<std::array<std::int64_t, 3>>() != l.bricks[i].box.hi)
                throw bad("piece " + std::to_string(i) + " does not match the decomposition of this tvvr");
        for (const auto& name : j.at("steps")) {
            step_file sf;
            sf.source = sf.data = index.parent_path() / name.get<std::string>();
            sf.length = l.step_file_bytes;
            sf.header_range = s.header_range;
            std::error_code ec;
            const auto size = fs::file_size(sf.data, ec);
            if (ec || size < l.step_file_bytes)
                throw error(sf.data.string() + ": missing or shorter than the " + std::to_string(l.step_file_bytes) +
                            " bytes the index says");
            s.steps.push_back(sf);
        }
        if (s.steps.empty()) throw bad("no steps");
        s.bricked = std::move(l);
        return s;
    } catch (const nlohmann::json::exception& e) {
        throw bad(std::string("malformed index: ") + e.what());
    }
}

}  // namespace tvvr
