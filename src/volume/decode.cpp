// From the bytes read for a step to native voxels: the step's encoding decodes them (each
// alternative's decoder is in its format's file), then the byte order, then the component. See
// series.hpp (decode_step) and docs/formats.md.
#include <cmath>
#include <cstring>
#include <limits>
#include <fstream>
#include <type_traits>

#include "common/memory.hpp"
#include "common/error.hpp"
#include "volume/series.hpp"

namespace tvvr {
namespace {

template <class T>
double as_double(const std::byte* p) {
    T v;
    std::memcpy(&v, p, sizeof v);
    return static_cast<double>(v);
}

double element(const std::byte* p, scalar_type t) {
    return visit_scalar(t, [&](auto v) { return as_double<decltype(v)>(p); });
}

// Keeps one component of interleaved values, or their magnitude (float, double for double).
std::vector<std::byte> pick_component(const step_file& f, scalar_type out_type, std::vector<std::byte> in,
                                      std::uint64_t voxels) {
    const std::size_t es = scalar_size(f.stored);
    const auto nc = static_cast<std::size_t>(f.components);
    std::vector<std::byte> out = allocating("the voxels of a step", voxels * scalar_size(out_type),
                                            [&] { return std::vector<std::byte>(voxels * scalar_size(out_type)); });
    for (std::uint64_t v = 0; v < voxels; ++v) {
        const std::byte* src = in.data() + v * nc * es;
        if (f.component >= 0) {
            std::memcpy(out.data() + v * es, src + static_cast<std::size_t>(f.component) * es, es);
            continue;
        }
        double sum = 0;
        for (std::size_t c = 0; c < nc; ++c) sum += std::pow(element(src + c * es, f.stored), 2);
        const double m = std::sqrt(sum);
        if (out_type == scalar_type::f64) {
            std::memcpy(out.data() + v * 8, &m, 8);
        } else {
            const float x = static_cast<float>(m);
            std::memcpy(out.data() + v * 4, &x, 4);
        }
    }
    return out;
}

// Masks and unpacks values of `f.stored` (one component) into `out_type` (cf_values).
template <class Out>
std::vector<std::byte> apply_cf_as(const step_file& f, std::span<const std::byte> in, std::uint64_t voxels) {
    const std::size_t es = scalar_size(f.stored);
    std::vector<std::byte> out = allocating("the voxels of a step", voxels * sizeof(Out),
                                            [&] { return std::vector<std::byte>(voxels * sizeof(Out)); });
    const cf_values& c = f.cf;
    for (std::uint64_t v = 0; v < voxels; ++v) {
        const double x = element(in.data() + v * es, f.stored);
        const bool masked = (c.fill_value && x == *c.fill_value) || (c.missing_value && x == *c.missing_value) ||
                            (c.valid_min && x < *c.valid_min) || (c.valid_max && x > *c.valid_max);
        const Out y = masked ? std::numeric_limits<Out>::quiet_NaN() : static_cast<Out>(x * c.scale + c.offset);
        std::memcpy(out.data() + v * sizeof(Out), &y, sizeof(Out));
    }
    return out;
}

}  // namespace

std::vector<std::byte> raw_bytes::decode(std::vector<std::byte> in, const step_file&, std::uint64_t) const { return in; }

std::string_view step_variable(const step_file& f) {
    if (const auto* l = std::get_if<hdf5_dataset>(&f.enc)) return l->variable;
    if (const auto* l = std::get_if<netcdf_variable>(&f.enc)) return l->variable;
    return {};
}

std::int64_t step_time_index(const step_file& f) {
    if (const auto* l = std::get_if<hdf5_dataset>(&f.enc)) return l->time_index;
    if (const auto* l = std::get_if<netcdf_variable>(&f.enc)) return l->time_index;
    return -1;
}

std::string encoding_name(const step_file& f) {
    return std::visit([](const auto& e) { return e.name(); }, f.enc);
}

bool read_as_voxels(const series& s, int step) {
    const step_file& f = s.steps.at(static_cast<std::size_t>(step));
    return std::holds_alternative<raw_bytes>(f.enc) && !f.big_endian && f.components == 1 && f.component == 0 &&
           !f.cf.active() && !s.bricked;
}

std::vector<std::byte> decode_step(const series& s, int step, std::vector<std::byte> file_bytes) {
    const step_file& f = s.steps.at(static_cast<std::size_t>(step));
    if (file_bytes.size() != f.length)
        throw error(f.data.string() + ": step " + std::to_string(step) + ": got " + std::to_string(file_bytes.size()) +
                    " bytes to decode, expected " + std::to_string(f.length));
    if (s.bricked) {
        std::vector<std::byte> whole(s.voxel_bytes());
        std::vector<std::byte> decoded;  // a compressed brick's voxels, one brick at a time
        for (int b = 0; b < s.bricked->decomp.size(); ++b) {
            const auto& e = s.bricked->bricks[static_cast<std::size_t>(b)];
            const stored_brick w = s.bricked->where(step, b);
            std::span<const std::byte> voxels = std::span(file_bytes).subspan(w.offset, w.length);
            if (s.bricked->compressed()) {
                decoded.resize(e.length);
                decode_stored_brick(s, step, b, voxels, decoded);
                voxels = decoded;
            }
            insert_box(whole, s.dims, s.type, voxels, e.box, s.bricked->decomp.cores[static_cast<std::size_t>(b)]);
        }
        return whole;
    }
    const auto voxels = static_cast<std::uint64_t>(s.dims.count());
    const std::uint64_t stored_bytes = voxels * static_cast<std::uint64_t>(f.components) * scalar_size(f.stored);
    const std::string name = f.data.string();
    std::vector<std::byte> out = std::visit([&](const auto& e) { return e.decode(std::move(file_bytes), f, stored_bytes); }, f.enc);
    const bool native = std::visit([](const auto& e) { return std::decay_t<decltype(e)>::native_order; }, f.enc);
    if (out.size() != stored_bytes)
        throw error(name + ": step " + std::to_string(step) + " decodes to " + std::to_string(out.size()) +
                    " bytes, expected " + std::to_string(stored_bytes));
    if (f.big_endian && !native) byte_swap(out, scalar_size(f.stored));
    if (f.components != 1 || f.component < 0) out = pick_component(f, s.type, std::move(out), voxels);
    if (f.cf.active())
        out = s.type == scalar_type::f64 ? apply_cf_as<double>(f, out, voxels) : apply_cf_as<float>(f, out, voxels);
    return out;
}

std::vector<std::byte> read_step(const series& s, int step) {
    const step_file& f = s.steps.at(static_cast<std::size_t>(step));
    std::vector<std::byte> bytes(f.length);
    std::ifstream in(f.data, std::ios::binary);
    in.seekg(static_cast<std::streamoff>(f.offset));
    in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    if (!in || static_cast<std::uint64_t>(in.gcount()) != f.length)
        throw error(f.data.string() + ": cannot read " + std::to_string(f.length) + " bytes at offset " +
                    std::to_string(f.offset));
    return decode_step(s, step, std::move(bytes));
}

}  // namespace tvvr
