// The init stage: normalization, central-difference gradients over the ghost layer, macro cells;
// compiled for every Highway target and dispatched at run time, so its loops vectorize for the
// widest instruction set the CPU has without -march=native.
#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>
#include <cstring>
#include <string>

#include <sys/mman.h>

#include "common/memory.hpp"
#include "common/checked.hpp"
#include "common/error.hpp"
#include "render/brick.hpp"
#include "render/init_simd.hpp"

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "render/init.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>
#include <hwy/contrib/math/math-inl.h>

HWY_BEFORE_NAMESPACE();
namespace tvvr::render::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;
namespace {

// Float voxels on the log scale, in lanes: (log10 v - l0) * inv clamped to [0, 1], NaN where v is
// not above 0 or not finite. The tail goes through the same vector code on a padded copy, so every
// voxel gets the same bits whichever brick holds it. Returns the number masked.
std::uint64_t normalize_log_floats(std::span<const std::byte> raw, std::span<float> out, float l0, float inv) {
    const hn::ScalableTag<float> d;
    const std::size_t N = hn::Lanes(d);
    const std::size_t n = out.size();
    std::memcpy(out.data(), raw.data(), n * sizeof(float));  // raw may be unaligned; out is floats
    std::uint64_t masked = 0;
    auto lanes = [&](float* p) {
        const auto v = hn::LoadU(d, p);
        const auto ok = hn::And(hn::Gt(v, hn::Zero(d)), hn::Le(v, hn::Set(d, std::numeric_limits<float>::max())));
        const auto l = hn::Log10(d, hn::IfThenElse(ok, v, hn::Set(d, 1.0f)));
        const auto s = hn::Clamp(hn::Mul(hn::Sub(l, hn::Set(d, l0)), hn::Set(d, inv)), hn::Zero(d), hn::Set(d, 1.0f));
        hn::StoreU(hn::IfThenElse(ok, s, hn::Set(d, std::numeric_limits<float>::quiet_NaN())), d, p);
        masked += hn::CountTrue(d, hn::Not(ok));
    };
    std::size_t i = 0;
    for (; i + N <= n; i += N) lanes(out.data() + i);
    if (i < n) {
        HWY_ALIGN float tail[hn::MaxLanes(d)];
        std::fill(tail, tail + N, 1.0f);  // log10 1 = 0: a finite value, not counted
        std::memcpy(tail, out.data() + i, (n - i) * sizeof(float));
        lanes(tail);
        std::memcpy(out.data() + i, tail, (n - i) * sizeof(float));
    }
    return masked;
}


// Returns the number of voxels that were NaN or infinite; they become NaN, which the ray caster
// draws in the map's NaN colour (an infinity would otherwise clamp to 1, the most opaque value).
template <class T>
std::uint64_t normalize(std::span<const std::byte> raw, std::span<float> out, value_range range, value_scale on) {
    if (on == value_scale::log) {
        // The same function for every voxel of every brick; values <= 0 have no logarithm and
        // are masked like NaN. Floats in lanes (a scalar log10 a voxel made the init 40 times
        // slower than the linear map); other types in double (a double voxel of 1e-300 is no float).
        if constexpr (std::is_same_v<T, float>)
            return normalize_log_floats(raw, out, static_cast<float>(std::log10(range.lo)),
                                        static_cast<float>(1.0 / (std::log10(range.hi) - std::log10(range.lo))));
        const double l0 = std::log10(range.lo), inv = 1.0 / (std::log10(range.hi) - l0);
        const std::byte* p = raw.data();
        std::uint64_t masked = 0;
        for (std::size_t i = 0; i < out.size(); ++i) {
            T v;
            std::memcpy(&v, p + i * sizeof(T), sizeof(T));
            const auto d = static_cast<double>(v);
            const bool ok = d > 0 && d <= std::numeric_limits<double>::max();  // not NaN, not <= 0, not +inf
            masked += ok ? 0 : 1;
            out[i] = ok ? static_cast<float>(std::clamp((std::log10(d) - l0) * inv, 0.0, 1.0)) : std::numeric_limits<float>::quiet_NaN();
        }
        return masked;
    }
    const double span = range.hi - range.lo;
    const float scale = span > 0 ? static_cast<float>(1.0 / span) : 0.0f;
    const float offset = static_cast<float>(range.lo);
    const std::size_t n = out.size();
    const std::byte* p = raw.data();
    std::uint64_t nonfinite = 0;
    for (std::size_t i = 0; i < n; ++i) {
        T v;
        std::memcpy(&v, p + i * sizeof(T), sizeof(T));  // raw may be unaligned
        const float f = std::clamp((static_cast<float>(v) - offset) * scale, 0.0f, 1.0f);
        if constexpr (std::is_floating_point_v<T>) {
            const bool finite = std::isfinite(v);
            nonfinite += finite ? 0 : 1;
            out[i] = finite ? f : std::numeric_limits<float>::quiet_NaN();
        } else {
            out[i] = f;
        }
    }
    return nonfinite;
}

// Neighbours of local index i along an axis for a central difference, and 1 / their distance:
// clamped to the volume (one-sided at its faces, as the whole volume does) and to the data box
// (only for ghost voxels, whose gradients no sample reads).
using detail::neighbours;
neighbours around(std::int64_t i, std::int64_t lo_global, std::int64_t n_local, std::int64_t dim) {
    const std::int64_t g = lo_global + i;
    std::int64_t m = std::max<std::int64_t>(g - 1, 0), p = std::min<std::int64_t>(g + 1, dim - 1);
    m = std::max(m, lo_global);
    p = std::min(p, lo_global + n_local - 1);
    const float inv = p > m ? (p - m == 2 ? 0.5f : 1.0f) : 0.0f;
    return {m - lo_global, p - lo_global, inv};
}

}  // namespace

// Everything after the checks: fills b (whose boxes are set) from raw, a chunk of planes at a
// time. The normalized values live only in a ring of the planes a chunk's gradients read (the
// chunk and one plane each side): the brick keeps its voxel words, and normalization, gradients
// and the macro cells' z windows each read planes that are still in L2. Before (session 7 and
// earlier), the whole brick was normalized into a values array first (4 bytes a voxel, a third of
// a brick's memory), which the gradient and macro-cell passes then read back from memory.
void fill(brick& b, voxel_view raw, scalar_type type, value_range range, value_scale scale) {
    const box3 data_box = b.data_box, core = b.core;
    const dims3 volume_dims = b.volume_dims;
    for (int a = 0; a < 3; ++a) b.size[a] = data_box.extent(a);
    const auto n = static_cast<std::size_t>(data_box.count());
    const std::int64_t sx = b.size[0], sy = b.size[1], sz = b.size[2];
    const std::size_t plane = static_cast<std::size_t>(sx * sy);
    // The voxel words' order (brick::axis_order): blocked pads each axis to whole 8^3 blocks.
    if (b.blocked) {
        const std::int64_t bx = (sx + 7) / 8, by = (sy + 7) / 8, bz = (sz + 7) / 8;
        b.order = {brick::axis_order{3, 7, 512, 1}, brick::axis_order{3, 7, 512 * bx, 8}, brick::axis_order{3, 7, 512 * bx * by, 64}};
        const auto words = static_cast<std::size_t>(512 * bx * by * bz);
        allocating("the voxel words of a brick", words * sizeof(b.voxels[0]), [&] { b.voxels.resize(words); });
    } else {
        b.order = {brick::axis_order{0, 0, 1, 0}, brick::axis_order{0, 0, sx, 0}, brick::axis_order{0, 0, sx * sy, 0}};
        allocating("the voxel words of a brick", n * sizeof(b.voxels[0]), [&] { b.voxels.resize(n); });
    }
    // Rows in the order of the words: in blocked order the 8 x 8 rows of a row of blocks in turn,
    // so the row of blocks (sx / 8 blocks of 4 KiB) is filled line after line before the next
    // (measured: x-fastest rows cost 4.6 ms more for 128^3, the stores spread over 256 blocks);
    // in linear order a plane at a time.
    const std::int64_t ry = b.blocked ? 8 : sy, rz = b.blocked ? 8 : 1;
    // Plane q of the data box is ring slot q % ring_n. A chunk z0 .. z0 + rz - 1 reads planes z0 - 1
    // .. z0 + rz (the central differences along z), all in the ring once plane z0 + rz is in.
    const auto ring_n = static_cast<std::size_t>(std::min<std::int64_t>(rz + 2, sz));
    std::vector<float> ring;  // (not thread_local: see the macro cells' scratch below)
    allocating("the normalized planes of a brick", ring_n * plane * sizeof(float), [&] { ring.resize(ring_n * plane); });
    auto slot = [&](std::int64_t q) { return ring.data() + plane * (static_cast<std::size_t>(q) % ring_n); };

    // Macro cells over sample cells: cell c covers cells [c*8, c*8+8), which interpolate voxels
    // [c*8, c*8+9); one more voxel each side absorbs rounding at cell faces.
    constexpr std::int64_t w = std::int64_t{1} << brick::cell_shift;
    for (int a = 0; a < 3; ++a) b.cells[a] = (b.size[a] + w - 1) / w;
    // Separable: each plane, as it is normalized, through the windows along y (per row of cells
    // and x), which are then folded into the z windows of the cells that hold the plane; then the
    // windows along x. Each voxel is read about 1.4 times instead of (11/8)^3 = 2.6 times; the
    // two passes over rows run along x, contiguous, in SIMD, and the z folds touch 1/8 of a
    // plane each (L1); the x pass, scalar, sees 1/64 of the voxels. (x first, as before, was a
    // scalar min and max per voxel: 4 ms of a 128^3 init; z windows over whole planes before y
    // were 0.2 ms more, their running minima a plane each.) std::min(lo, x) keeps lo when x is
    // NaN: NaN voxels stay out of the ranges, in any order.
    const std::int64_t cx_n = b.cells[0], cy_n = b.cells[1], cz_n = b.cells[2];
    auto lo_of = [](std::int64_t c) { return std::max<std::int64_t>(c * w - 1, 0); };
    auto hi_of = [](std::int64_t c, std::int64_t n) { return std::min(c * w + w + 2, n); };
    // Scratch (0.3 MiB at 128^3, the ring another 0.2). Not kept in thread_locals: glibc aborts
    // when it cannot register a thread_local's destructor, which a failed allocation on a node
    // thread's first init made a SIGABRT. Fresh memory each init would cost its page faults
    // again, but glibc keeps freed blocks in the thread's arena (keep_freed_memory,
    // common/huge_pages.hpp), so the next init reuses them. ylo/yhi: per macro-cell row (cy, cz)
    // and per x, the range over its y and z windows; plo/phi: the same over one plane's y windows.
    const auto row = static_cast<std::size_t>(sx);
    std::vector<float> ylo(row * static_cast<std::size_t>(cy_n * cz_n), 1.0f), yhi(row * static_cast<std::size_t>(cy_n * cz_n), 0.0f);
    std::vector<float> plo(row * static_cast<std::size_t>(cy_n)), phi(row * static_cast<std::size_t>(cy_n));

    // Plane q normalized into its slot, its NaN voxels of the core counted (each voxel of a step
    // once, over the bricks), and folded into the z windows of the macro cells that hold it.
    std::uint64_t nonfinite = 0, core_nonfinite = 0;
    const std::size_t elem = scalar_size(type);
    auto load_plane = [&](std::int64_t q) {
        float* out = slot(q);
        // Row by row out of the view (normalize gives each voxel the same bits whatever the
        // length of the run it is called on), or the whole plane when its rows are contiguous.
        const bool whole_plane = raw.row_stride == sx && (raw.plane_stride == sx * sy || sz == 1);
        const std::int64_t rows = whole_plane ? 1 : sy, row_voxels = whole_plane ? sx * sy : sx;
        std::uint64_t bad = 0;
        for (std::int64_t y = 0; y < rows; ++y) {
            const auto at = static_cast<std::size_t>(q * raw.plane_stride + y * raw.row_stride) * elem;
            const auto in = raw.bytes.subspan(at, static_cast<std::size_t>(row_voxels) * elem);
            const std::span<float> dst(out + y * sx, static_cast<std::size_t>(row_voxels));
            bad += visit_scalar(type, [&](auto v) { return normalize<decltype(v)>(in, dst, range, scale); });
        }
        nonfinite += bad;
        const std::int64_t gz = data_box.lo[2] + q;
        if (bad > 0 && gz >= core.lo[2] && gz < core.hi[2])  // only where there is something to count
            for (std::int64_t y = core.lo[1]; y < core.hi[1]; ++y)
                for (std::int64_t x = core.lo[0]; x < core.hi[0]; ++x)
                    core_nonfinite += std::isnan(out[(x - data_box.lo[0]) + sx * (y - data_box.lo[1])]) ? 1 : 0;
        std::fill(plo.begin(), plo.end(), 1.0f);
        std::fill(phi.begin(), phi.end(), 0.0f);
        for (std::int64_t cy = 0; cy < cy_n; ++cy) {
            float* lo = plo.data() + row * static_cast<std::size_t>(cy);
            float* hi = phi.data() + row * static_cast<std::size_t>(cy);
            for (std::int64_t y = lo_of(cy), y1 = hi_of(cy, sy); y < y1; ++y) {
                const float* in = out + row * static_cast<std::size_t>(y);
                for (std::size_t x = 0; x < row; ++x) {
                    lo[x] = std::min(lo[x], in[x]);
                    hi[x] = std::max(hi[x], in[x]);
                }
            }
        }
        const std::size_t cells_row = row * static_cast<std::size_t>(cy_n);
        for (std::int64_t cz = std::max<std::int64_t>((q - w - 1) / w, 0); cz < cz_n && lo_of(cz) <= q; ++cz) {
            if (q >= hi_of(cz, sz)) continue;
            float* lo = ylo.data() + cells_row * static_cast<std::size_t>(cz);
            float* hi = yhi.data() + cells_row * static_cast<std::size_t>(cz);
            for (std::size_t i = 0; i < cells_row; ++i) {
                lo[i] = std::min(lo[i], plo[i]);
                hi[i] = std::max(hi[i], phi[i]);
            }
        }
    };

    const auto xa = around(0, data_box.lo[0], sx, volume_dims.x);
    const auto xb = around(sx - 1, data_box.lo[0], sx, volume_dims.x);
    std::vector<std::uint32_t> row_scratch(b.blocked ? static_cast<std::size_t>(2 * sx) : 0);
    std::int64_t loaded = 0;  // planes 0 .. loaded - 1 have been normalized
    for (std::int64_t z0 = 0; z0 < sz; z0 += rz) {
        for (const std::int64_t need = std::min(z0 + rz + 1, sz); loaded < need; ++loaded) load_plane(loaded);
        for (std::int64_t y0 = 0; y0 < sy; y0 += ry)
            for (std::int64_t z = z0; z < std::min(z0 + rz, sz); ++z) {
                const auto zn = around(z, data_box.lo[2], sz, volume_dims.z);
                const float* pz = slot(z);
                const float* pzm = slot(zn.minus);
                const float* pzp = slot(zn.plus);
                for (std::int64_t y = y0; y < std::min(y0 + ry, sy); ++y) {
                    const auto yn = around(y, data_box.lo[1], sy, volume_dims.y);
                    const float* r = pz + sx * y;
                    const float* rym = pz + sx * yn.minus;
                    const float* ryp = pz + sx * yn.plus;
                    const float* rzm = pzm + sx * y;
                    const float* rzp = pzp + sx * y;
                    detail::dispatch_gradients_of_row({r, rym, ryp, rzm, rzp, yn.inv, zn.inv, xa, xb, sx,
                                                       reinterpret_cast<std::uint32_t*>(b.voxels.data() + b.word_index(0, y, z)),
                                                       b.order[0].shift, b.order[0].outer, row_scratch.data()});
                }
            }
    }
    // Counted over the core only, so that the bricks of a step count each voxel once.
    b.nonfinite = core_nonfinite;
    b.has_nan = nonfinite > 0;

    b.cell_range.assign(static_cast<std::size_t>(cx_n * cy_n * cz_n), {1.0f, 0.0f});
    for (std::int64_t r = 0; r < cy_n * cz_n; ++r) {
        const float* lo = ylo.data() + row * static_cast<std::size_t>(r);
        const float* hi = yhi.data() + row * static_cast<std::size_t>(r);
        auto* out = &b.cell_range[static_cast<std::size_t>(cx_n * r)];
        for (std::int64_t cx = 0; cx < cx_n; ++cx)
            for (std::int64_t x = lo_of(cx), x1 = hi_of(cx, sx); x < x1; ++x) {
                out[cx][0] = std::min(out[cx][0], lo[x]);
                out[cx][1] = std::max(out[cx][1], hi[x]);
            }
    }
}

}  // namespace tvvr::render::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace tvvr::render {
namespace {

std::string box_text(const box3& b) {
    std::string s = "[";
    for (int a = 0; a < 3; ++a)
        s += (a ? ", " : "") + std::to_string(b.lo[a]) + ".." + std::to_string(b.hi[a]);
    return s + ")";
}

}  // namespace

HWY_EXPORT(fill);

namespace {

void check_boxes(const box3& data_box, const box3& core, dims3 volume_dims) {
    if (data_box.empty() || !box3::whole(volume_dims).contains(data_box) || !data_box.contains(core) || core.empty())
        throw error("brick with data box " + box_text(data_box) + " and core " + box_text(core) +
                    " does not fit a " + std::to_string(volume_dims.x) + "x" + std::to_string(volume_dims.y) + "x" +
                    std::to_string(volume_dims.z) + " volume");
}

void fill_checked(brick& b, voxel_view raw, scalar_type type, box3 data_box, box3 core, dims3 volume_dims, value_range range,
                  voxel_order order, value_scale scale) {
    b.data_box = data_box;
    b.core = core;
    b.volume_dims = volume_dims;
    b.blocked = order == voxel_order::blocked;
    HWY_DYNAMIC_DISPATCH(fill)(b, raw, type, range, scale);
}

}  // namespace

void prepare_brick(brick& b, box3 data_box, voxel_order order) {
    if (data_box.empty()) return;
    std::int64_t words = data_box.count();
    if (order == voxel_order::blocked) {
        words = 512;
        for (int a = 0; a < 3; ++a) words *= (data_box.extent(a) + 7) / 8;
    }
    b.voxels.resize(static_cast<std::size_t>(words));
    // One write a 4 KiB page (a 2 MiB huge page takes its first); volatile, so it is not elided.
    auto touch = [](void* p, std::size_t bytes) {
        auto* c = static_cast<volatile unsigned char*>(p);
        for (std::size_t i = 0; i < bytes; i += 4096) c[i] = 0;
    };
    touch(b.voxels.data(), b.voxels.size() * sizeof(half4));
}

brick init_brick(std::span<const std::byte> raw, scalar_type type, box3 data_box, box3 core, dims3 volume_dims,
                 value_range range, voxel_order order, value_scale scale) {
    brick b;
    init_brick(b, raw, type, data_box, core, volume_dims, range, order, scale);
    return b;
}

void init_brick(brick& b, std::span<const std::byte> raw, scalar_type type, box3 data_box, box3 core, dims3 volume_dims,
                value_range range, voxel_order order, value_scale scale) {
    check_boxes(data_box, core, volume_dims);
    const auto bytes = checked_mul(static_cast<std::uint64_t>(data_box.count()), scalar_size(type));
    if (!bytes || *bytes != raw.size())
        throw error("brick " + box_text(data_box) + ": got " + std::to_string(raw.size()) + " bytes of " +
                    std::string(scalar_name(type)) + ", need " + (bytes ? std::to_string(*bytes) : "too many"));
    const std::int64_t sx = data_box.extent(0), sy = data_box.extent(1);
    fill_checked(b, voxel_view{raw, sx, sx * sy}, type, data_box, core, volume_dims, range, order, scale);
}

void init_brick(brick& b, voxel_view raw, scalar_type type, box3 data_box, box3 core, dims3 volume_dims,
                value_range range, voxel_order order, value_scale scale) {
    check_boxes(data_box, core, volume_dims);
    // The last voxel of the box is (sx - 1) + (sy - 1) row_stride + (sz - 1) plane_stride; rows
    // may not overlap (a row is at most row_stride, a plane at most plane_stride).
    const std::int64_t sx = data_box.extent(0), sy = data_box.extent(1), sz = data_box.extent(2);
    const std::uint64_t elem = scalar_size(type);
    const bool nested = raw.row_stride >= sx && raw.plane_stride / sy >= raw.row_stride;
    const auto planes = checked_mul(static_cast<std::uint64_t>(sz - 1), static_cast<std::uint64_t>(std::max<std::int64_t>(raw.plane_stride, 0)));
    const auto rows = checked_mul(static_cast<std::uint64_t>(sy - 1), static_cast<std::uint64_t>(std::max<std::int64_t>(raw.row_stride, 0)));
    const auto last = planes && rows ? checked_add(*planes, *rows + static_cast<std::uint64_t>(sx)) : std::nullopt;
    const auto end = last ? checked_mul(*last, elem) : std::nullopt;
    if (!nested || !end || *end > raw.bytes.size())
        throw error("brick " + box_text(data_box) + ": a view of " + std::to_string(raw.bytes.size()) + " bytes with rows every " +
                    std::to_string(raw.row_stride) + " and planes every " + std::to_string(raw.plane_stride) + " voxels of " +
                    std::string(scalar_name(type)) + " does not hold it");
    fill_checked(b, raw, type, data_box, core, volume_dims, range, order, scale);
}

}  // namespace tvvr::render
#endif  // HWY_ONCE
