// Bricked store writing and opening, and the box copies that cut a volume into bricks.
#include "volume/bricked.hpp"

#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cstdlib>
#include <cmath>
#include <cstring>
#include <functional>
#include <optional>
#include <string_view>

#include <nlohmann/json.hpp>

#include "common/error.hpp"
#include "common/list_dir.hpp"
#include "common/out_of_memory.hpp"
#include "common/parse_json.hpp"
#include "common/read_file.hpp"
#include "common/stop_signal.hpp"
#include "common/write_file.hpp"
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

stored_brick bricked_layout::where(int step, int brick) const {
    if (!compressed()) {
        const brick_extent& e = bricks.at(static_cast<std::size_t>(brick));
        return {e.offset, e.length, 0};
    }
    return stored.at(static_cast<std::size_t>(step)).at(static_cast<std::size_t>(brick));
}

std::uint64_t bricked_layout::step_bytes(int step) const {
    if (!compressed()) return step_file_bytes;
    const stored_brick& last = stored.at(static_cast<std::size_t>(step)).back();
    return last.offset + last.length;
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
    std::vector<std::byte> out(static_cast<std::size_t>(box.count()) * scalar_size(type));
    extract_box_into(out, src, dims, type, box);
    return out;
}

void extract_box_into(std::span<std::byte> out, std::span<const std::byte> src, dims3 dims, scalar_type type, const box3& box) {
    check_box(dims, box, "extract_box");
    const std::size_t vs = scalar_size(type);
    if (src.size() != static_cast<std::uint64_t>(dims.count()) * vs)
        throw error("extract_box: " + std::to_string(src.size()) + " bytes given for the volume");
    if (out.size() != static_cast<std::uint64_t>(box.count()) * vs)
        throw error("extract_box: " + std::to_string(out.size()) + " bytes of room for a box of " + std::to_string(box.count()) + " voxels");
    const std::size_t row = static_cast<std::size_t>(box.extent(0)) * vs;
    std::size_t o = 0;
    for (std::int64_t z = box.lo[2]; z < box.hi[2]; ++z)
        for (std::int64_t y = box.lo[1]; y < box.hi[1]; ++y) {
            const auto i = static_cast<std::size_t>((z * dims.y + y) * dims.x + box.lo[0]) * vs;
            std::memcpy(out.data() + o, src.data() + i, row);
            o += row;
        }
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
// The codec as the index records it: the library, its mode and every parameter decoding needs.
nlohmann::json codec_json(const brick_codec& c) {
    if (const auto* r = std::get_if<zfp_rate>(&c)) return {{"name", "zfp"}, {"mode", "fixed-rate"}, {"rate", r->rate}};
    if (const auto* a = std::get_if<zfp_accuracy>(&c))
        return {{"name", "zfp"}, {"mode", "fixed-accuracy"}, {"tolerance", a->tolerance}};
    return {{"name", "blosc"}, {"compressor", lossless_compressor}, {"level", lossless_level}, {"shuffle", "byte"}};
}
brick_codec codec_of_json(const nlohmann::json& j, const std::function<error(const std::string&)>& bad) {
    const std::string name = j.at("name").get<std::string>();
    if (name == "blosc") {
        // blosc's own header says which of its compressors made a buffer; the index names it for
        // people and other readers.
        const std::string comp = j.at("compressor").get<std::string>();
        if ((comp != "zstd" && comp != "lz4") || j.at("shuffle") != "byte")
            throw bad("codec: blosc with '" + comp + "' and shuffle '" + j.at("shuffle").dump() + "' (this tvvr reads zstd or lz4 with byte shuffle)");
        return lossless{};
    }
    if (name != "zfp") throw bad("codec '" + name + "' unknown (this tvvr reads zfp and blosc)");
    const std::string mode = j.at("mode").get<std::string>();
    if (mode == "fixed-rate") {
        const double r = j.at("rate").get<double>();
        if (!(r > 0 && r <= 64)) throw bad("codec: zfp rate out of range");
        return zfp_rate{r};
    }
    if (mode == "fixed-accuracy") {
        const double t = j.at("tolerance").get<double>();
        if (!(t > 0 && std::isfinite(t))) throw bad("codec: zfp tolerance out of range");
        return zfp_accuracy{t};
    }
    throw bad("codec: zfp mode '" + mode + "' unknown");
}
value_range union_of(value_range a, value_range b) { return {std::min(a.lo, b.lo), std::max(a.hi, b.hi)}; }
// Widens `acc` to `r` (none: as it was).
void widen(std::optional<value_range>& acc, const std::optional<value_range>& r) {
    if (r) acc = acc ? union_of(*acc, *r) : *r;
}
nlohmann::json range_json(value_range r) { return nlohmann::json::array({r.lo, r.hi}); }

std::string step_name(int i) {
    char n[32];
    std::snprintf(n, sizeof n, "step_%04d.bricks", i);
    return n;
}
}  // namespace

namespace {

// `out` may be replaced only when it is absent, an empty directory, or a bricked store (its
// index and step files, nothing else): a convert must never delete a person's other files.
void check_replaceable(const fs::path& out) {
    std::error_code ec;
    const auto st = fs::status(out, ec);
    if (!fs::exists(st)) return;
    if (!fs::is_directory(st)) throw error(out.string() + ": exists and is not a directory");
    const bool listed = for_each_name(out, [&](std::string_view n) {
        const std::string name(n);
        const bool ours = name == bricked_index_name || (name.rfind("step_", 0) == 0 && fs::path(name).extension() == ".bricks");
        if (!ours)
            throw error(out.string() + ": holds '" + name +
                        "', which is not part of a bricked store; give a new or empty directory, or a store to replace");
    });
    if (!listed) throw error(out.string() + ": cannot list (" + std::strerror(errno) + ")");
}

// Removes temporaries of earlier converts into `out` whose process is gone (killed mid-write).
void remove_stale_temporaries(const fs::path& parent, const std::string& prefix) {
    (void)for_each_name(parent, [&](std::string_view name) {
        if (name.rfind(prefix, 0) != 0) return;
        const std::string pid_text(name.substr(prefix.size()));
        const int pid = std::atoi(pid_text.c_str());
        if (pid > 0 && std::to_string(pid) == pid_text && ::kill(pid, 0) != 0 && errno == ESRCH)
            (void)remove_flat_directory((parent / name).c_str());
    });
}

// Puts the finished directory `tmp` where `out` is: a plain rename when `out` is absent, an
// atomic exchange (renameat2 RENAME_EXCHANGE) when it holds an old store, whose files are then
// removed with `tmp`. A reader opens the old store or the new one, never a mix of the two.
void publish(const fs::path& tmp, const fs::path& out) {
    std::error_code ec;
    if (!fs::exists(out, ec)) {
        if (::rename(tmp.c_str(), out.c_str()) != 0)
            throw error(out.string() + ": cannot rename the finished store into place: " + std::strerror(errno));
        return;
    }
    if (::renameat2(AT_FDCWD, tmp.c_str(), AT_FDCWD, out.c_str(), RENAME_EXCHANGE) != 0) {
        const int e = errno;
        if (e != EINVAL && e != ENOSYS)
            throw error(out.string() + ": cannot exchange the finished store with the old one: " + std::strerror(e));
        // A file system without RENAME_EXCHANGE: move the old store aside first. A reader in
        // between finds no store (an error), still never a mix.
        const fs::path old = tmp.string() + ".old";
        const temporary_directory_in_flight old_in_flight(old);
        if (::rename(out.c_str(), old.c_str()) != 0)
            throw error(out.string() + ": cannot move the old store aside: " + std::strerror(errno));
        if (::rename(tmp.c_str(), out.c_str()) != 0) {
            const int r = errno;
            ::rename(old.c_str(), out.c_str());
            throw error(out.string() + ": cannot rename the finished store into place: " + std::strerror(r));
        }
        (void)remove_flat_directory(old.c_str());
        return;
    }
    (void)remove_flat_directory(tmp.c_str());  // now the old store
}

}  // namespace

bricked_layout convert_to_bricked(const series& in, const fs::path& out_arg, int n, value_range range,
                                  const brick_codec& codec, bool range_chosen) {
    if constexpr (std::endian::native != std::endian::little)
        throw error("the bricked store is little endian; this machine is not");
    check_codec_fits(codec, in.type);
    bricked_layout l = make_bricked_layout(in.dims, in.type, n);
    l.codec = codec;
    fs::path out = out_arg;
    if (out.filename().empty()) out = out.parent_path();  // "store/" is "store"
    check_replaceable(out);
    const fs::path parent = out.parent_path().empty() ? fs::path(".") : out.parent_path();
    std::error_code ec;
    fs::create_directories(parent, ec);
    if (ec) throw error(parent.string() + ": cannot create (" + ec.message() + ")");
    // The store is written whole in a temporary directory beside `out`, then put in its place.
    const std::string prefix = "." + out.filename().string() + ".tmp-";
    remove_stale_temporaries(parent, prefix);
    const fs::path tmp = parent / (prefix + std::to_string(::getpid()));
    (void)remove_flat_directory(tmp.c_str());
    // From here until it is published or removed, the last net (an allocation failing where it
    // cannot be reported) removes the temporary store too.
    const temporary_directory_in_flight in_flight(tmp);
    if (!fs::create_directory(tmp, ec) || ec)
        throw error(out.string() + ": cannot create a temporary directory beside it (" + ec.message() + ")");
    try {
        nlohmann::json idx;
        idx["format"] = "tvvr-bricked";
        // Version 2 has a codec: a tvvr that reads only version 1 refuses it instead of reading
        // encoded bytes as voxels. An uncompressed store stays version 1, byte for byte.
        idx["version"] = l.compressed() ? 2 : 1;
        idx["dims"] = {in.dims.x, in.dims.y, in.dims.z};
        idx["type"] = std::string(scalar_name(in.type));
        idx["spacing"] = in.spacing;
        idx["origin"] = in.origin;
        for (const auto& g : in.step_geometry) idx["step_geometry"].push_back({{"spacing", g.spacing}, {"origin", g.origin}});
        idx["range"] = {range.lo, range.hi};
        idx["bricks"] = n;
        idx["alignment"] = bricked_alignment;
        if (l.compressed()) {
            // The pieces' boxes and decoded lengths; where each step's bricks lie is in "stored".
            idx["codec"] = codec_json(codec);
            idx["raw_step_file_bytes"] = l.step_file_bytes;
            for (const auto& e : l.bricks) idx["pieces"].push_back({{"box", box_json(e.box)}, {"length", e.length}});
        } else {
            idx["step_file_bytes"] = l.step_file_bytes;
            for (const auto& e : l.bricks)
                idx["pieces"].push_back({{"box", box_json(e.box)}, {"offset", e.offset}, {"length", e.length}});
        }
        std::vector<std::byte> file(l.step_file_bytes);
        std::vector<std::byte> decoded;  // one brick decoded again, as a reader will
        if (l.compressed())
            for (const auto& e : l.bricks) decoded.resize(std::max<std::size_t>(decoded.size(), e.length));
        for (int s = 0; s < in.size(); ++s) {
            throw_if_stop_requested();  // SIGINT (tvvr convert): the temporary store goes below
            const auto vox = read_step(in, s);
            if (l.compressed()) {
                // Each brick encoded and placed at the next multiple of the alignment, so a node's
                // brick is still one read that O_DIRECT can do in place.
                file.clear();
                std::vector<stored_brick> where;
                nlohmann::json row = nlohmann::json::array();
                std::optional<value_range> dec_range;
                for (const auto& e : l.bricks) {
                    const auto enc = encode_brick(codec, extract_box(vox, in.dims, in.type, e.box), in.type, e.box);
                    // Decoded here as decode_stored_brick will: the values a node or the host
                    // renders, ghost layers included (a voxel of two bricks decodes differently
                    // in each), so the index's range holds every one of them.
                    const std::span<std::byte> dec(decoded.data(), static_cast<std::size_t>(e.length));
                    decode_brick(codec, enc, in.type, e.box, dec);
                    widen(dec_range, finite_range(dec, in.type));
                    stored_brick b{file.size(), enc.size(), brick_checksum(enc)};
                    file.insert(file.end(), enc.begin(), enc.end());
                    file.resize((file.size() + bricked_alignment - 1) / bricked_alignment * bricked_alignment);
                    row.push_back({b.offset, b.length, b.checksum});
                    where.push_back(b);
                }
                // The last brick's padding is not written: the file ends where its bytes do.
                file.resize(where.back().offset + where.back().length);
                idx["stored"].push_back(std::move(row));
                l.stored.push_back(std::move(where));
                // A step with no finite value at all: [0, 1], as the range scan takes it.
                const bricked_layout::step_ranges sr{scan_range(vox, in.type), dec_range.value_or(value_range{})};
                idx["step_ranges"].push_back({{"input", range_json(sr.input)}, {"decoded", range_json(sr.decoded)}});
                l.decoded_range = l.decoded_range ? union_of(*l.decoded_range, sr.decoded) : sr.decoded;
                l.ranges.push_back(sr);
            } else {
                std::fill(file.begin(), file.end(), std::byte{0});
                for (const auto& e : l.bricks) {
                    const auto b = extract_box(vox, in.dims, in.type, e.box);
                    std::copy(b.begin(), b.end(), file.begin() + static_cast<std::ptrdiff_t>(e.offset));
                }
            }
            write_bytes_checked(tmp / step_name(s), file, out / step_name(s));
            idx["steps"].push_back(step_name(s));
        }
        if (l.compressed()) {
            idx["decoded_range"] = range_json(*l.decoded_range);
            idx["range_chosen"] = range_chosen;
        }
        const std::string text = idx.dump(1) + "\n";
        write_bytes_checked(tmp / bricked_index_name, std::as_bytes(std::span(text.data(), text.size())),
                            out / bricked_index_name);
        publish(tmp, out);
    } catch (...) {
        (void)remove_flat_directory(tmp.c_str());
        throw;
    }
    return l;
}

void decode_stored_brick(const series& in, int step, int brick, std::span<const std::byte> stored, std::span<std::byte> out) {
    const bricked_layout& l = *in.bricked;
    const stored_brick w = l.where(step, brick);
    const std::string where = in.steps.at(static_cast<std::size_t>(step)).data.string() + ": brick " + std::to_string(brick);
    if (stored.size() != w.length)
        throw error(where + ": " + std::to_string(stored.size()) + " bytes read, the index says " + std::to_string(w.length));
    if (l.compressed() && brick_checksum(stored) != w.checksum)
        throw error(where + ": corrupt (its checksum differs from the index's)");
    try {
        decode_brick(l.codec, stored, in.type, l.bricks.at(static_cast<std::size_t>(brick)).box, out);
    } catch (const error& e) {
        throw error(where + ": " + e.what());
    }
}

series open_bricked_store(const fs::path& index) {
    // Bounded, and a FIFO or a device refused at once (common/read_file.hpp).
    const auto j = parse_json(read_control_file(index, json_limit_bytes, "a tvvr bricked store index (JSON)"), index.string());
    auto bad = [&](const std::string& what) { return error(index.string() + ": " + what); };
    try {
        if (j.at("format") != "tvvr-bricked" || (j.at("version") != 1 && j.at("version") != 2))
            throw bad("not a tvvr bricked index (version 1, or 2 with a codec)");
        const bool compressed = j.at("version") == 2;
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
        // Stores written before the origin was kept have none: 0, as they were drawn.
        if (j.contains("origin")) s.origin = j.at("origin").get<std::array<double, 3>>();
        s.header_range = value_range{j.at("range").at(0).get<double>(), j.at("range").at(1).get<double>()};
        // The layout is recomputed from dims and bricks; the stored offsets must agree with it,
        // so a stale index from another decomposition is caught here, not as wrong pixels.
        bricked_layout l = make_bricked_layout(s.dims, s.type, j.at("bricks").get<int>());
        const auto& pieces = j.at("pieces");
        if (pieces.size() != l.bricks.size()) throw bad("field 'pieces' does not match 'bricks'");
        for (std::size_t i = 0; i < l.bricks.size(); ++i)
            if ((!compressed && pieces[i].at("offset").get<std::uint64_t>() != l.bricks[i].offset) ||
                pieces[i].at("length").get<std::uint64_t>() != l.bricks[i].length ||
                pieces[i].at("box").at("lo").get<std::array<std::int64_t, 3>>() != l.bricks[i].box.lo ||
                pieces[i].at("box").at("hi").get<std::array<std::int64_t, 3>>() != l.bricks[i].box.hi)
                throw bad("piece " + std::to_string(i) + " does not match the decomposition of this tvvr");
        if (compressed) {
            l.codec = codec_of_json(j.at("codec"), bad);
            check_codec_fits(l.codec, s.type);
        }
        const auto& steps = j.at("steps");
        if (compressed && (!j.at("stored").is_array() || j.at("stored").size() != steps.size()))
            throw bad("field 'stored' does not have one entry per step");
        // The decoded values' ranges (a version-2 index written before they were recorded has
        // none: its range is the input's, and a lossy store's host decode reports the values
        // just outside it as clipped). A range the data gave is widened to the decoded values,
        // per step and over the series, so a frame maps every value the nodes render; a range
        // chosen with convert's --range stays as chosen.
        auto range_of = [&](const nlohmann::json& r, const std::string& what) {
            const auto fail = [&] { return bad("field '" + what + "': expected [lo, hi], finite, lo <= hi"); };
            if (!r.is_array() || r.size() != 2 || !r[0].is_number() || !r[1].is_number()) throw fail();
            const value_range v{r[0].get<double>(), r[1].get<double>()};
            if (!std::isfinite(v.lo) || !std::isfinite(v.hi) || !(v.lo <= v.hi)) throw fail();
            return v;
        };
        bool widen = false;
        if (compressed && j.contains("decoded_range")) {
            l.decoded_range = range_of(j.at("decoded_range"), "decoded_range");
            const auto& sr = j.at("step_ranges");
            if (!sr.is_array() || sr.size() != steps.size()) throw bad("field 'step_ranges' does not have one entry per step");
            for (const auto& e : sr)
                l.ranges.push_back({range_of(e.at("input"), "step_ranges"), range_of(e.at("decoded"), "step_ranges")});
            widen = !j.value("range_chosen", false);
            if (widen) s.header_range = union_of(*s.header_range, *l.decoded_range);
        }
        for (std::size_t st = 0; st < steps.size(); ++st) {
            step_file sf;
            sf.source = sf.data = index.parent_path() / steps[st].get<std::string>();
            sf.header_range = widen ? union_of(l.ranges[st].input, l.ranges[st].decoded) : s.header_range;
            std::error_code ec;
            const auto size = fs::file_size(sf.data, ec);
            if (compressed) {
                if (ec) throw error(sf.data.string() + ": missing (" + ec.message() + "), the index names it");
                // Each brick where the index says, in order, aligned, within the file: a cut file
                // is named with its first brick that does not fit.
                const auto& row = j.at("stored").at(st);
                if (row.size() != l.bricks.size())
                    throw bad("step " + std::to_string(st) + ": 'stored' has " + std::to_string(row.size()) + " bricks, not " +
                              std::to_string(l.bricks.size()));
                std::vector<stored_brick> where;
                std::uint64_t at = 0;
                for (std::size_t b = 0; b < row.size(); ++b) {
                    stored_brick w{row[b].at(0).get<std::uint64_t>(), row[b].at(1).get<std::uint64_t>(),
                                   row[b].at(2).get<std::uint32_t>()};
                    if (w.offset < at || w.offset % bricked_alignment != 0 || w.length == 0 || w.length > (std::uint64_t{1} << 40))
                        throw bad("step " + std::to_string(st) + ", brick " + std::to_string(b) + ": offset " +
                                  std::to_string(w.offset) + " and length " + std::to_string(w.length) + " do not follow the brick before");
                    if (const auto* r = std::get_if<zfp_rate>(&l.codec); r && w.length != zfp_rate_bytes(r->rate, s.type, l.bricks[b].box))
                        throw bad("step " + std::to_string(st) + ", brick " + std::to_string(b) + ": length " + std::to_string(w.length) +
                                  " is not what zfp's fixed rate gives its box");
                    if (w.offset + w.length > size)
                        throw error(sf.data.string() + ": brick " + std::to_string(b) + " is cut short: the file holds " +
                                    std::to_string(size) + " bytes, the brick ends at " + std::to_string(w.offset + w.length) +
                                    " (the index says)");
                    at = w.offset + w.length;
                    where.push_back(w);
                }
                sf.length = at;
                l.stored.push_back(std::move(where));
            } else {
                sf.length = l.step_file_bytes;
                if (ec || size < l.step_file_bytes)
                    throw error(sf.data.string() + ": missing or shorter than the " + std::to_string(l.step_file_bytes) +
                                " bytes the index says");
            }
            s.steps.push_back(sf);
        }
        if (s.steps.empty()) throw bad("no steps");
        if (j.contains("step_geometry")) {
            const auto& g = j.at("step_geometry");
            if (g.size() != s.steps.size()) throw bad("field 'step_geometry' does not have one entry per step");
            for (const auto& e : g)
                s.step_geometry.push_back({e.at("spacing").get<std::array<double, 3>>(), e.at("origin").get<std::array<double, 3>>()});
        }
        s.bricked = std::move(l);
        return s;
    } catch (const nlohmann::json::exception& e) {
        throw bad(std::string("malformed index: ") + e.what());
    }
}

}  // namespace tvvr
