// render_brick: the per-call set-up (table, visible macro cells, clip box, screen rectangle) and
// the choice of kernel; the loops themselves are in raycast_scalar-inl.hpp and raycast_simd.cpp.
#include "render/raycast.hpp"

#include <optional>
#include <algorithm>
#include <cmath>
#include <limits>

#include "common/memory.hpp"
#include "common/error.hpp"
#include "render/preintegration.hpp"
#include "render/raycast_kernels.hpp"

namespace tvvr::render {
namespace {

using detail::inf;
using detail::rect;
// 3x3 inverse of the matrix with columns a, b, c (for projecting box corners to pixels).
struct mat3 {
    double m[3][3];
    vec3 apply(const vec3& v) const {
        return {m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2], m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
                m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2]};
    }
};
bool invert_columns(const vec3& a, const vec3& b, const vec3& c, mat3& out) {
    const double det = a[0] * (b[1] * c[2] - b[2] * c[1]) - b[0] * (a[1] * c[2] - a[2] * c[1]) + c[0] * (a[1] * b[2] - a[2] * b[1]);
    if (std::abs(det) < 1e-300) return false;
    const double id = 1.0 / det;
    // Rows of the inverse are the cross products of the other two columns.
    const vec3 r0{b[1] * c[2] - b[2] * c[1], b[2] * c[0] - b[0] * c[2], b[0] * c[1] - b[1] * c[0]};
    const vec3 r1{c[1] * a[2] - c[2] * a[1], c[2] * a[0] - c[0] * a[2], c[0] * a[1] - c[1] * a[0]};
    const vec3 r2{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
    for (int j = 0; j < 3; ++j) {
        out.m[0][j] = r0[j] * id;
        out.m[1][j] = r1[j] * id;
        out.m[2][j] = r2[j] * id;
    }
    return true;
}

// Pixels whose rays can meet box [lo, hi]: the bounding rectangle of its projected corners, with
// a margin; the whole frame when a corner is not in front of the eye.
rect screen_rect(const camera& cam, const vec3& lo, const vec3& hi) {
    rect all{0, 0, cam.width, cam.height};
    mat3 inv;
    if (!invert_columns(cam.ortho ? cam.pixel_dx : cam.corner, cam.ortho ? cam.pixel_dy : cam.pixel_dx,
                        cam.ortho ? cam.forward : cam.pixel_dy, inv))
        return all;
    double fx0 = inf, fy0 = inf, fx1 = -inf, fy1 = -inf;
    for (int i = 0; i < 8; ++i) {
        const vec3 q{(i & 1) ? hi[0] : lo[0], (i & 2) ? hi[1] : lo[1], (i & 4) ? hi[2] : lo[2]};
        double fx, fy;
        if (cam.ortho) {
            const vec3 s = inv.apply({q[0] - cam.corner[0], q[1] - cam.corner[1], q[2] - cam.corner[2]});
            fx = s[0];
            fy = s[1];
        } else {
            const vec3 s = inv.apply({q[0] - cam.eye[0], q[1] - cam.eye[1], q[2] - cam.eye[2]});
            if (s[0] <= 1e-9) return all;  // behind or at the eye: no bounded projection
            fx = s[1] / s[0];
            fy = s[2] / s[0];
        }
        fx0 = std::min(fx0, fx);
        fx1 = std::max(fx1, fx);
        fy0 = std::min(fy0, fy);
        fy1 = std::max(fy1, fy);
    }
    auto clampi = [](double v, int n) { return static_cast<int>(std::clamp(v, 0.0, static_cast<double>(n))); };
    return {clampi(std::floor(fx0) - 2, cam.width), clampi(std::floor(fy0) - 2, cam.height),
            clampi(std::ceil(fx1) + 2, cam.width), clampi(std::ceil(fy1) + 2, cam.height)};
}

}  // namespace

render_stats render_brick(const brick& b, const camera& cam, const transfer_function& tf, const render_options& opt,
                          image& out) {
    if (!(opt.step_voxels > 0)) throw error("sample step must be positive");
    if (out.width != cam.width || out.height != cam.height || out.rgba.size() != out.pixels() * 4)
        out = allocating("a partial image", static_cast<std::uint64_t>(cam.width) * static_cast<std::uint64_t>(cam.height) * 16,
                         [&] { return image(cam.width, cam.height); });
    else
        std::fill(out.rgba.begin(), out.rgba.end(), 0.0f);
    render_stats stats;
    if (opt.stop != nullptr && opt.stop->load(std::memory_order_relaxed)) {  // relaxed: see render_options::stop
        stats.stopped = true;
        return stats;
    }

    const dims3 D = b.volume_dims;
    const bool preint = opt.preintegrated;
    // A segment's ends lie half a step from an owned sample: within the one-voxel ghost layer for
    // steps up to two voxels (the ray direction is a unit vector in voxel space).
    if (preint && opt.step_voxels > 2 && !(b.data_box == box3::whole(D)))
        throw error("pre-integrated sampling of a volume split into bricks needs a step of at most 2 voxels (a segment "
                    "reaches half a step past its sample; the ghost layer is one voxel deep)");
    tf_table table;
    std::optional<preint_table> own_ptable;
    const preint_table* ptable = opt.preint;
    if (preint && !ptable) ptable = &own_ptable.emplace(make_preint_table(tf, opt.step_voxels / 2, opt.preint_table_size));  // half segments
    if (!preint)
        table = make_table(tf, opt.step_voxels);
    const std::array<float, 4>& nan_entry = preint ? ptable->nan_entry : table.nan_entry;
    // NaN samples take the table's NaN colour (ParaView's NanColor) where it is not clear; macro
    // cells do not see NaN, so such a brick skips no cell.
    const bool nan_shows = b.has_nan && nan_entry[3] > 0;
    std::vector<std::int32_t> visible(b.cell_range.size());
    for (std::size_t i = 0; i < visible.size(); ++i) {
        const float lo = b.cell_range[i][0], hi = b.cell_range[i][1];
        visible[i] = nan_shows || (preint ? ptable->any_visible(lo, hi) : table.any_visible(lo, hi)) ? 1 : 0;
    }
    // Pre-integrated, a sample is transparent when its segment is: both end values must lie in
    // invisible ranges. Up to a step of two voxels the ends (half a step away) are within the voxel
    // margin of the sample's cell range; up to a step of two cells (16 voxels) they lie in that
    // cell or one of its 26 neighbours, whose ranges overlap, so a cell is skipped only when all
    // 27 are invisible; beyond that nothing is skipped.
    if (preint && opt.step_voxels > 2) {
        const std::int64_t cw = std::int64_t{1} << brick::cell_shift;
        const std::vector<std::int32_t> own = visible;
        for (std::int64_t cz = 0; cz < b.cells[2]; ++cz)
            for (std::int64_t cy = 0; cy < b.cells[1]; ++cy)
                for (std::int64_t cx = 0; cx < b.cells[0]; ++cx) {
                    std::int32_t v = opt.step_voxels > static_cast<double>(2 * cw) ? 1 : 0;
                    for (std::int64_t z = std::max<std::int64_t>(cz - 1, 0); z <= std::min(cz + 1, b.cells[2] - 1) && !v; ++z)
                        for (std::int64_t y = std::max<std::int64_t>(cy - 1, 0); y <= std::min(cy + 1, b.cells[1] - 1) && !v; ++y)
                            for (std::int64_t x = std::max<std::int64_t>(cx - 1, 0); x <= std::min(cx + 1, b.cells[0] - 1) && !v; ++x)
                                v = own[static_cast<std::size_t>(x + b.cells[0] * (y + b.cells[1] * z))];
                    visible[static_cast<std::size_t>(cx + b.cells[0] * (cy + b.cells[1] * cz))] = v;
                }
    }

    const vec3 whole_lo{0, 0, 0}, whole_hi{double(D.x - 1), double(D.y - 1), double(D.z - 1)};
    // Owned region; the outer faces of the volume extend to infinity, so a sample that rounds a
    // hair outside the volume still has exactly one owner.
    float own_lo[3], own_hi[3];
    vec3 box_lo, box_hi;  // the owned region within the volume, as a closed box for slab tests
    for (int a = 0; a < 3; ++a) {
        own_lo[a] = b.core.lo[a] == 0 ? -std::numeric_limits<float>::infinity() : static_cast<float>(b.core.lo[a]);
        own_hi[a] = b.core.hi[a] == D[a] ? std::numeric_limits<float>::infinity() : static_cast<float>(b.core.hi[a]);
        box_lo[a] = static_cast<double>(b.core.lo[a]);
        box_hi[a] = std::min(static_cast<double>(b.core.hi[a]), whole_hi[a]);
    }
    // Clip to the bounding box of the visible macro cells (widened by a voxel): every owned sample
    // outside it is exactly transparent, so rays and ray ends outside it are never marched.
    double invisible_fraction = 0;
    bool all_visible = false;
    if (opt.skip_empty) {
        std::int64_t vlo[3] = {b.cells[0], b.cells[1], b.cells[2]}, vhi[3] = {-1, -1, -1};
        std::int64_t shown = 0;  // visible cells, all inside the box they span
        for (std::int64_t cz = 0; cz < b.cells[2]; ++cz)
            for (std::int64_t cy = 0; cy < b.cells[1]; ++cy)
                for (std::int64_t cx = 0; cx < b.cells[0]; ++cx) {
                    if (!visible[static_cast<std::size_t>(cx + b.cells[0] * (cy + b.cells[1] * cz))]) continue;
                    ++shown;
                    const std::int64_t c[3] = {cx, cy, cz};
                    for (int a = 0; a < 3; ++a) {
                        vlo[a] = std::min(vlo[a], c[a]);
                        vhi[a] = std::max(vhi[a], c[a]);
                    }
                }
        if (vhi[0] < 0) return stats;  // nothing this brick owns can be seen
        const std::int64_t in_box = (vhi[0] - vlo[0] + 1) * (vhi[1] - vlo[1] + 1) * (vhi[2] - vlo[2] + 1);
        invisible_fraction = 1.0 - static_cast<double>(shown) / static_cast<double>(in_box);
        all_visible = shown == static_cast<std::int64_t>(visible.size());
        for (int a = 0; a < 3; ++a) {
            box_lo[a] = std::max(box_lo[a], static_cast<double>(b.data_box.lo[a] + (vlo[a] << brick::cell_shift) - 1));
            box_hi[a] = std::min(box_hi[a], static_cast<double>(b.data_box.lo[a] + ((vhi[a] + 1) << brick::cell_shift) + 1));
            if (box_lo[a] > box_hi[a]) return stats;
        }
    }

    detail::cast_setup cs;
    cs.b = &b;
    cs.cam = &cam;
    static_assert(sizeof(table.entries[0]) == 4 * sizeof(float));
    if (preint) {
        cs.preint = ptable->entries.front().data();
        cs.preint_n = ptable->size;
    } else {
        cs.lut = table.entries.front().data();
        cs.lut_n = static_cast<int>(table.entries.size());
    }
    cs.visible = visible.data();
    cs.invisible_fraction = invisible_fraction;
    cs.all_visible = all_visible;
    cs.nan_shows = nan_shows;
    for (int c = 0; c < 4; ++c) cs.nan_rgba[c] = nan_entry[static_cast<std::size_t>(c)];
    cs.skip_empty = opt.skip_empty;
    cs.shaded = opt.shaded;
    cs.gradients_from_values = opt.gradients == render_options::gradient_source::from_values;
    cs.ert = static_cast<float>(opt.ert);
    cs.step = opt.step_voxels;
    cs.jitter = opt.jitter;
    cs.whole_lo = whole_lo;
    cs.whole_hi = whole_hi;
    cs.box_lo = box_lo;
    cs.box_hi = box_hi;
    for (int a = 0; a < 3; ++a) {
        cs.own_lo[a] = own_lo[a];
        cs.own_hi[a] = own_hi[a];
    }
    cs.r = screen_rect(cam, box_lo, box_hi);
    cs.stop = opt.stop;
    cs.check_setup = opt.check_setup;
    cs.march = opt.march;
    cs.prefetch = opt.prefetch;
    cs.out = &out;
    return opt.kernel == render_options::kernel_kind::scalar ? detail::dispatch_scalar(cs) : detail::dispatch_simd(cs);
}

}  // namespace tvvr::render
