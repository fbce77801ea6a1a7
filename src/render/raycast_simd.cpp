// The SIMD ray caster: one ray per lane, lanes refilled from a stream of rays as theirs end, and
// runtime dispatch (Highway) to the widest instruction set the CPU has.
#include <cstddef>
#include <algorithm>
#include <type_traits>
#include <cstring>
#include <cstdint>
#include <limits>
#include <vector>

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "render/raycast_simd.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include "render/raycast_kernels.hpp"
#include "render/raycast_scalar-inl.hpp"
#include "render/raycast_rays-inl.hpp"
#include "render/block_loads-inl.hpp"
#include "render/raycast_walk-inl.hpp"

HWY_BEFORE_NAMESPACE();
namespace tvvr::render::detail::HWY_NAMESPACE {
namespace {

constexpr std::size_t max_lanes = HWY_MAX_BYTES / sizeof(float);

}  // namespace


render_stats cast_simd(const cast_setup& cs) {
    const hn::ScalableTag<float> df;
    const hn::RebindToSigned<decltype(df)> di;
    const hn::RebindToUnsigned<decltype(df)> du;
    using VF = hn::Vec<decltype(df)>;
    using VI = hn::Vec<decltype(di)>;
    const std::size_t N = hn::Lanes(df);
    // All lanes where NaN samples show (a NaN colour), none otherwise.
    const auto nan_lanes = hn::Ne(hn::Set(df, cs.nan_shows ? 1.0f : 0.0f), hn::Zero(df));

    const brick& b = *cs.b;
    const camera& cam = *cs.cam;
    render_stats stats;
    // Gather indices are computed in 32 bits: larger bricks take the scalar loop, which gives the
    // same frame.
    if (b.voxels.size() >= (std::size_t{1} << 29)) return cast_scalar(cs);

    const dims3 D = b.volume_dims;
    const VF pmax[3] = {hn::Set(df, float(D.x - 1)), hn::Set(df, float(D.y - 1)), hn::Set(df, float(D.z - 1))};
    const VI cmax[3] = {hn::Set(di, std::max<std::int32_t>(int(D.x) - 2, 0)), hn::Set(di, std::max<std::int32_t>(int(D.y) - 2, 0)),
                        hn::Set(di, std::max<std::int32_t>(int(D.z) - 2, 0))};
    const VI lo[3] = {hn::Set(di, int(b.data_box.lo[0])), hn::Set(di, int(b.data_box.lo[1])), hn::Set(di, int(b.data_box.lo[2]))};
    const auto sx = static_cast<std::int32_t>(b.size[0]), sxy = static_cast<std::int32_t>(b.size[0] * b.size[1]);
    const std::int32_t ox = b.size[0] > 1 ? 1 : 0, oy = b.size[1] > 1 ? sx : 0, oz = b.size[2] > 1 ? sxy : 0;
    // A corner's word is at brick::word_index: per axis (l >> shift) * outer + (l & mask) * inner.
    const VI up[3] = {hn::Set(di, b.size[0] > 1 ? 1 : 0), hn::Set(di, b.size[1] > 1 ? 1 : 0), hn::Set(di, b.size[2] > 1 ? 1 : 0)};
    const int ord_shift = b.order[0].shift;  // the same on every axis
    VI ord_mask[3], ord_outer[3], ord_inner[3];
    for (int a = 0; a < 3; ++a) {
        ord_mask[a] = hn::Set(di, static_cast<std::int32_t>(b.order[static_cast<std::size_t>(a)].mask));
        ord_outer[a] = hn::Set(di, static_cast<std::int32_t>(b.order[static_cast<std::size_t>(a)].outer));
        ord_inner[a] = hn::Set(di, static_cast<std::int32_t>(b.order[static_cast<std::size_t>(a)].inner));
    }
    auto part = [&](int a, VI l) {
        return hn::Add(hn::Mul(hn::ShiftRightSame(l, ord_shift), ord_outer[a]), hn::Mul(hn::And(l, ord_mask[a]), ord_inner[a]));
    };
    const VI cells0 = hn::Set(di, int(b.cells[0])), cells1 = hn::Set(di, int(b.cells[1]));
    // 64-bit words: a voxel's (gx | gy << 16) and (gz | code << 16); a table entry's (r, g) and (b, a).
    const auto* words = reinterpret_cast<const std::int64_t*>(b.voxels.data());
    const auto* lut = reinterpret_cast<const std::int64_t*>(cs.lut);
    const bool has_nan = b.has_nan;
    const VF inv_value_scale = hn::Set(df, 1.0f / brick::value_scale);
    const VI nan_code = hn::Set(di, brick::nan_code);
    const VF lut_scale = hn::Set(df, static_cast<float>(cs.lut_n - 1));
    const VI lut_last = hn::Set(di, cs.lut_n - 2);
    const float dt = static_cast<float>(cs.step);
    const VF vdt = hn::Set(df, dt), inv_dt = hn::Set(df, 1.0f / dt);
    const VF inv_sp[3] = {hn::Set(df, float(1 / cam.spacing[0])), hn::Set(df, float(1 / cam.spacing[1])),
                          hn::Set(df, float(1 / cam.spacing[2]))};
    const VF light[3] = {hn::Set(df, float(cam.light[0])), hn::Set(df, float(cam.light[1])), hn::Set(df, float(cam.light[2]))};
    const VF ambient = hn::Set(df, 0.3f), diffuse_k = hn::Set(df, 0.7f), specular_k = hn::Set(df, 0.35f);
    const VF zero = hn::Zero(df), one = hn::Set(df, 1.0f), vert = hn::Set(df, cs.ert);
    const float cw = static_cast<float>(std::int64_t{1} << brick::cell_shift);
    // Pre-integrated classification (see the scalar loop): the 2-D table, entries as two 64-bit
    // words (r, g) and (b, a), and the front samples' cell indices clamped to the data box.
    const bool preint = cs.preint != nullptr;
    const auto* ptab = reinterpret_cast<const std::int64_t*>(cs.preint);
    const VF p_scale = hn::Set(df, static_cast<float>(cs.preint_n - 1));
    const VI p_last = hn::Set(di, cs.preint_n - 2), p_n = hn::Set(di, cs.preint_n), p_row = hn::Set(di, 2 * cs.preint_n);
    const VI lmax[3] = {hn::Set(di, static_cast<std::int32_t>(std::max<std::int64_t>(b.size[0] - 2, 0))),
                        hn::Set(di, static_cast<std::int32_t>(std::max<std::int64_t>(b.size[1] - 2, 0))),
                        hn::Set(di, static_cast<std::int32_t>(std::max<std::int64_t>(b.size[2] - 2, 0)))};
    // Pairs of corners by 128-bit loads (linear order, more than one voxel along x); the row
    // offsets of corners (x, y + 1, z), (x, y, z + 1) and (x, y + 1, z + 1) from (x, y, z).
    const bool pair_loads = block_loads && !b.blocked && b.size[0] > 1;
    const std::ptrdiff_t ry = b.size[1] > 1 ? b.order[1].outer : 0, rz = b.size[2] > 1 ? b.order[2].outer : 0;
    const std::ptrdiff_t row_off[4] = {0, ry, rz, ry + rz};
    const VI v_ry = hn::Set(di, static_cast<std::int32_t>(ry)), v_rz = hn::Set(di, static_cast<std::int32_t>(rz));
    // Bricks larger than the last-level cache: the 4 corner rows of each lane's sample
    // prefetch_steps steps on are prefetched (linear order). There the march waits on memory: at
    // 512^3 (two bricks of 0.54 GB) perf put a third of the march's samples on the first corner
    // loads, and the prefetch made the ray cast 12-20 % faster (docs/rendering.md, "Performance").
    // In bricks that fit the cache it costs more than it hides (8 % at 128^3, measured), so
    // smaller bricks are not prefetched (render_options::prefetch forces either). Blocked order and
    // gathers do without. A prefetch changes no bit of the frame.
    constexpr std::size_t prefetch_min_bytes = std::size_t{32} << 20;
    constexpr std::int32_t prefetch_steps = 4;
    using prefetch_kind = render_options::simd_prefetch;
    const bool prefetch = pair_loads && (cs.prefetch == prefetch_kind::automatic ? b.voxels.size() * sizeof(half4) >= prefetch_min_bytes
                                                                                 : cs.prefetch == prefetch_kind::on);
    const VI v_ahead = hn::Set(di, prefetch_steps);
    // The value code is the high half of a word's second 32 bits.
    const auto* words32 = reinterpret_cast<const std::int32_t*>(b.voxels.data());

    // Lanes are refilled once a quarter of them have finished, not at the first: a refill stores
    // and reloads every lane's state, and waiting for 4 of 16 lanes was 3 % faster than for 1
    // (measured at AVX3; 2, 3, 4 and 6 were alike).
    const std::size_t refill_at = std::max<std::size_t>(N / 4, 1);
    std::uint64_t n_rays = 0, n_samples = 0, n_skipped = 0;

    // Phase 1, the walk (raycast_walk-inl.hpp): the rays of the rectangle through the macro
    // cells, into runs of samples in visible cells; the march then takes only those samples: a
    // lane reaching the end of a run goes straight to the next one in the same step. Before, a
    // lane entering an invisible cell spent a whole step of the march on the jump (all its loads
    // and arithmetic masked off): a third of the lane-steps of the default scene. The walk costs
    // a ray's whole length, whatever the march then takes: it pays where many cells are skipped,
    // or where no ray stops early. Where nearly every cell is visible and rays end by their
    // opacity (the opaque scene: about 12 samples a ray) walking was 15 % slower than the march's
    // own cell checks, so those bricks march directly. Measured at AVX3, one process each (ray
    // cast against the scalar loop, direct then walked): default scene (55-67 % of the cells
    // invisible) 2.52x, 2.88x; steep map (75 %) 2.57x, 2.91x; opaque (0 %, ERT 0.98) 3.07x, 2.61x;
    // opaque without ERT 3.27x, 3.51x; grayscale (0 %, long rays) 3.29x, 3.54x. Walking in rounds
    // of 16-64 samples a ray (so that rays that stop early are not walked to their end) lost more
    // to the rounds than it saved, on every scene. Where every macro cell of the brick is visible
    // (opaque and grayscale) there is nothing to walk: a ray's run is its owned samples, with no
    // cell checks in the march (3.52x and 3.72x).
    using march_kind = render_options::simd_march;
    const bool walk = cs.skip_empty && (cs.march == march_kind::automatic ? cs.all_visible || cs.invisible_fraction > 0.3 || cs.ert >= 1.0f
                                                                          : cs.march == march_kind::walked);
    // Not thread_locals: glibc aborts when it cannot register a thread_local's destructor (a
    // failed allocation on a node thread's first frame was a SIGABRT). A frame's 300 KiB come
    // back from the thread's malloc arena, which keeps freed blocks (keep_freed_memory).
    std::vector<walked_ray> walked;
    std::vector<sample_run> runs;
    ray_stream rays(cs);
    bool stream_done = false;

    // Phase 2, the march: lanes take the walked rays in order (or, marching directly, the stream's).
    std::size_t next_ray = 0;
    bool exhausted = false;
    float* out = cs.out->rgba.data();
    // (set for each chunk: runs may move as it grows)
    const sample_run* run_at = nullptr;
    const std::int32_t* run_words = nullptr;  // lo, hi of run r at 2r, 2r + 1

    auto lerp = [](VF a, VF b2, VF f) { return hn::MulAdd(f, hn::Sub(b2, a), a); };
    // Word loads (gather64, half_lo, half_hi): block_loads-inl.hpp.

    VI skipped_v = hn::Zero(di);
    // The lanes' state lives in vectors for a whole march; a refill writes the new rays' fields
    // into their lanes with masked broadcasts. Before, the refill stored each new ray's fields
    // lane by lane into arrays that the march then loaded as vectors: loads that wait for the
    // scalar stores to reach the cache (no store forwarding from several narrower stores). The
    // opaque scene, a refill every 3.4 steps, became 3 % faster (Zen 5 VM, session 7; the default
    // scene within the noise).
    // The prefetch is a compile-time switch of the march, so the march without it is the code it
    // was before. (With a run-time branch in the loop instead, the 128^3 ray cast, which does not
    // prefetch, read 31.5 against 27.3 ms in one window of alternated processes: not resolved from
    // the noise, but not worth the risk.)
    auto march = [&](auto walk_tag, auto prefetch_tag) {
        constexpr bool walked_runs = decltype(walk_tag)::value;
        constexpr bool prefetching = decltype(prefetch_tag)::value;
        const VI iota = hn::Iota(di, 0);
        // Every lane idle: no pixel, finished (k past kb).
        VI k = hn::Set(di, 1), kb = hn::Zero(di), run_end = hn::Zero(di), ri = hn::Zero(di), pixel = hn::Set(di, -1);
        VI ray_kb = hn::Zero(di), pk = hn::Set(di, -2), last = hn::Zero(di);
        VF acc[4] = {zero, zero, zero, zero}, o[3] = {zero, zero, zero}, d[3] = {zero, zero, zero}, t0 = zero, pv = zero;
        VF inv_d[3], never[3], face[3];
        HWY_ALIGN float a_acc[4][max_lanes];
        HWY_ALIGN std::int32_t a_pixel[max_lanes], a_kb[max_lanes], a_ray_kb[max_lanes];
        for (;;) {
            // Writes the finished lanes' pixels and gives them new rays; ends when no lane is
            // left. The skips the scalar loop counts: the owned samples before a ray's first run,
            // between its runs (when the march passes them) and after its last (unless its
            // opacity ended it). Only the finished lanes are visited (their mask bits).
            const auto finished = hn::Or(hn::RebindMask(df, hn::Gt(k, kb)), hn::Ge(acc[3], vert));
            std::uint64_t m = lane_bits(df, finished);
            bool any = m != all_lane_bits(df);  // a lane goes on
            if (m != 0) {
                for (int c = 0; c < 4; ++c) hn::Store(acc[c], df, a_acc[c]);
                hn::Store(pixel, di, a_pixel);
                hn::Store(kb, di, a_kb);
                hn::Store(ray_kb, di, a_ray_kb);
            }
            bool refilled = false;
            for (; m != 0; m &= m - 1) {
                const auto j = static_cast<std::size_t>(__builtin_ctzll(m));
                const auto lane = hn::Eq(iota, hn::Set(di, static_cast<std::int32_t>(j)));
                const auto lane_f = hn::RebindMask(df, lane);
                if (a_pixel[j] >= 0) {
                    float* px = out + 4 * static_cast<std::size_t>(a_pixel[j]);
                    for (int c = 0; c < 4; ++c) px[c] = a_acc[c][j];
                    if (!(a_acc[3][j] >= cs.ert)) n_skipped += static_cast<std::uint64_t>(a_ray_kb[j] - a_kb[j]);
                    pixel = hn::IfThenElse(lane, hn::Set(di, -1), pixel);
                }
                while (!exhausted) {
                    const ray_run* s = nullptr;
                    std::int32_t px = -1, k0 = 0, end0 = 0, ri0 = 0, kb0 = 0;
                    ray_run fresh;
                    if constexpr (walked_runs) {
                        if (next_ray == walked.size()) {
                            exhausted = true;
                            break;
                        }
                        const walked_ray& r = walked[next_ray++];
                        ++n_rays;
                        if (r.count == 0) {  // nothing visible: every owned sample skipped
                            n_skipped += static_cast<std::uint64_t>(r.s.kb - r.s.ka) + 1;
                            float* o0 = out + 4 * static_cast<std::size_t>(r.pixel);
                            for (int c = 0; c < 4; ++c) o0[c] = 0.0f;
                            continue;
                        }
                        const sample_run& first = run_at[r.first];
                        n_skipped += static_cast<std::uint64_t>(first.lo - r.s.ka);
                        s = &r.s;
                        px = r.pixel;
                        k0 = first.lo;
                        end0 = first.hi;
                        ri0 = r.first;
                        kb0 = run_at[r.first + r.count - 1].hi;
                    } else {
                        if (!rays.next(fresh, px)) {
                            exhausted = true;
                            break;
                        }
                        ++n_rays;
                        s = &fresh;
                        k0 = fresh.ka;
                        kb0 = fresh.kb;
                        end0 = cs.skip_empty ? fresh.ka - 1 : fresh.kb;
                    }
                    auto put_i = [&](VI& v, std::int32_t x) { v = hn::IfThenElse(lane, hn::Set(di, x), v); };
                    auto put_f = [&](VF& v, float x) { v = hn::IfThenElse(lane_f, hn::Set(df, x), v); };
                    put_i(pixel, px);
                    put_i(ray_kb, s->kb);
                    put_i(pk, s->ka - 2);  // no front value yet
                    put_i(last, s->last);
                    put_i(k, k0);
                    put_i(kb, kb0);
                    put_i(run_end, end0);
                    if constexpr (walked_runs) put_i(ri, ri0);
                    put_f(t0, s->t0);
                    for (int a = 0; a < 3; ++a) {
                        put_f(o[a], s->o[a]);
                        put_f(d[a], s->d[a]);
                    }
                    for (int c = 0; c < 4; ++c) acc[c] = hn::IfThenZeroElse(lane_f, acc[c]);
                    any = refilled = true;
                    break;
                }
            }
            if (!any) break;
            if constexpr (!walked_runs) {
                // The direct march's constants of the macro-cell exit, per lane as the scalar loop
                // computes them per ray (IEEE division: the same bits): 1 / d (0 where d = 0), +inf
                // for an axis the ray runs parallel to, and the exit face's offset.
                if (refilled)
                    for (int a = 0; a < 3; ++a) {
                        const auto nz = hn::Ne(d[a], zero);
                        inv_d[a] = hn::IfThenElseZero(nz, hn::Div(one, hn::IfThenElse(nz, d[a], one)));
                        never[a] = hn::IfThenZeroElse(nz, hn::Set(df, std::numeric_limits<float>::infinity()));
                        face[a] = hn::Sub(hn::Add(hn::Set(df, static_cast<float>(b.data_box.lo[a])), hn::IfThenElseZero(hn::Gt(d[a], zero), hn::Set(df, cw))), o[a]);
                    }
            }
            const auto live = hn::Gt(pixel, hn::Set(di, -1));
            // March until some live lane finishes (or, while rays remain, any lane is idle).
            for (;;) {
                const auto alive_i = hn::AndNot(hn::Gt(k, kb), live);
                const auto alive = hn::And(hn::RebindMask(df, alive_i), hn::Lt(acc[3], vert));
                if (exhausted ? hn::AllFalse(df, alive) : hn::CountTrue(df, hn::Not(alive)) >= refill_at)
                    break;
                // Past its run's end, a lane goes on at the next run's first sample (there is one: kb
                // is the last run's end), counting the skipped samples in between.
                const auto next_run = hn::And(hn::RebindMask(di, alive), hn::Gt(k, run_end));
                if (walked_runs && !hn::AllFalse(di, next_run)) {
                    ri = hn::IfThenElse(next_run, hn::Add(ri, hn::Set(di, 1)), ri);
                    const VI at2 = hn::ShiftLeft<1>(hn::IfThenElseZero(next_run, ri));
                    const VI nlo = hn::GatherIndex(di, run_words, at2), nhi = hn::GatherIndex(di, run_words, hn::Add(at2, hn::Set(di, 1)));
                    skipped_v = hn::Add(skipped_v, hn::IfThenElseZero(next_run, hn::Sub(hn::Sub(nlo, run_end), hn::Set(di, 1))));
                    k = hn::IfThenElse(next_run, nlo, k);
                    run_end = hn::IfThenElse(next_run, nhi, run_end);
                }
                const VF t = hn::MulAdd(hn::ConvertTo(df, k), vdt, t0);
                VI i[3];
                VF f[3];
                for (int a = 0; a < 3; ++a) {
                    const VF p = hn::MulAdd(t, d[a], o[a]);
                    const VF q = hn::Min(hn::Max(p, zero), pmax[a]);
                    const VI ii = hn::Min(trunc_in_range(di, q), cmax[a]);
                    f[a] = hn::Sub(q, hn::ConvertTo(df, ii));
                    i[a] = hn::IfThenElseZero(hn::RebindMask(di, alive), hn::Sub(ii, lo[a]));
                }
                if constexpr (prefetching) {
                    // Every lane's corner rows prefetch_steps samples on (where a run ends before
                    // them, in a cell the lane may skip: a wasted prefetch). An idle lane's stale
                    // state clamps into the brick like any other: a prefetch never faults, but its
                    // address is computed as a pointer into the buffer, so it stays inside.
                    const VF tp = hn::MulAdd(hn::ConvertTo(df, hn::Add(k, v_ahead)), vdt, t0);
                    VI lp[3];
                    for (int a = 0; a < 3; ++a) {
                        const VF q = hn::Min(hn::Max(hn::MulAdd(tp, d[a], o[a]), zero), pmax[a]);
                        lp[a] = hn::Min(hn::Max(hn::Sub(trunc_in_range(di, q), lo[a]), hn::Zero(di)), lmax[a]);
                    }
                    HWY_ALIGN std::int32_t at[max_lanes];
                    hn::Store(hn::Add(lp[0], hn::Add(hn::Mul(lp[1], v_ry), hn::Mul(lp[2], v_rz))), di, at);
                    for (std::size_t j = 0; j < N; ++j)
                        for (int r = 0; r < 4; ++r) __builtin_prefetch(words + at[j] + row_off[r]);
                }
                auto sample = alive;
                if constexpr (!walked_runs) {
                    const auto enter = next_run;
                    if (!hn::AllFalse(di, enter)) {
                        // Entering a macro cell: the last sample before the ray leaves it, and whether
                        // the table shows anything in it (exactly as the scalar loop decides).
                        const VI c = hn::Add(hn::ShiftRight<brick::cell_shift>(i[0]),
                                             hn::Mul(cells0, hn::Add(hn::ShiftRight<brick::cell_shift>(i[1]),
                                                                     hn::Mul(cells1, hn::ShiftRight<brick::cell_shift>(i[2])))));
                        VF t_exit = hn::Set(df, std::numeric_limits<float>::infinity());
                        for (int a = 0; a < 3; ++a) {
                            const VF fc = hn::Add(hn::ConvertTo(df, hn::ShiftLeft<brick::cell_shift>(hn::ShiftRight<brick::cell_shift>(i[a]))), face[a]);
                            t_exit = hn::Min(t_exit, hn::Add(hn::Mul(fc, inv_d[a]), never[a]));
                        }
                        const VF kf = hn::Min(hn::Floor(hn::Mul(hn::Sub(t_exit, t0), inv_dt)), hn::ConvertTo(df, kb));
                        const VI k_exit = hn::Max(k, trunc_in_range(di, kf));
                        const VI vis = hn::GatherIndex(di, cs.visible, hn::IfThenElseZero(enter, c));
                        const auto invisible = hn::And(enter, hn::Eq(vis, hn::Zero(di)));
                        skipped_v = hn::Add(skipped_v, hn::IfThenElseZero(invisible, hn::Add(hn::Sub(k_exit, k), hn::Set(di, 1))));
                        run_end = hn::IfThenElse(enter, k_exit, run_end);
                        // Skipped lanes jump past the cell (k_exit + 1 after the common ++k below).
                        k = hn::IfThenElse(invisible, k_exit, k);
                        sample = hn::AndNot(hn::RebindMask(df, invisible), sample);
                    }
                }
                const VI kc = k;  // the sample's index, for the sampling lanes
                k = hn::IfThenElse(hn::RebindMask(di, alive), hn::Add(k, hn::Set(di, 1)), k);
                if (hn::AllFalse(df, sample)) continue;
                n_samples += hn::CountTrue(df, sample);

                // The 8 corners' words: gradients and value codes in one 64-bit word each.
                VI w0[8], w1[8];
                VF v8[8];
                const auto sm = hn::RebindMask(di, sample);
                const VI l0 = hn::IfThenElseZero(sm, i[0]), l1 = hn::IfThenElseZero(sm, i[1]), l2 = hn::IfThenElseZero(sm, i[2]);
                if (pair_loads) {
                    // Linear order: corners x and x + 1 are neighbouring words, and the 4 rows lie at
                    // fixed offsets from the first.
                    // A corner's word in linear order: x + y * row + z * plane (brick::word_index).
                    auto word_at = [&](VI x, VI y, VI z) { return hn::Add(x, hn::Add(hn::Mul(y, v_ry), hn::Mul(z, v_rz))); };
                    HWY_ALIGN std::int32_t at[max_lanes];
                    hn::Store(word_at(l0, l1, l2), di, at);
                    const std::int64_t* ptr[max_lanes];
                    for (std::size_t j = 0; j < N; ++j) ptr[j] = words + at[j];
                    // Unrolled, the rows' words stay in registers: as a loop, clang stored each
                    // row's four vectors to the stack and read them back for the values and the
                    // gradients (ray cast 0.984-0.995 of the loop's time, in-process A/B,
                    // session 12).
#if defined(__clang__)
#pragma clang loop unroll(full)
#endif
                    for (int r = 0; r < 4; ++r) {
                        VI t[4];
                        load_transposed(di, ptr, row_off[r], t);
                        w0[2 * r] = t[0];
                        w1[2 * r] = t[1];
                        w0[2 * r + 1] = t[2];
                        w1[2 * r + 1] = t[3];
                    }
                } else {
                    const VI xp[2] = {part(0, l0), part(0, hn::Add(l0, up[0]))};
                    const VI y0 = part(1, l1), y1 = part(1, hn::Add(l1, up[1]));
                    const VI z0 = part(2, l2), z1 = part(2, hn::Add(l2, up[2]));
                    const VI yzp[4] = {hn::Add(y0, z0), hn::Add(y1, z0), hn::Add(y0, z1), hn::Add(y1, z1)};
                    for (int c = 0; c < 8; ++c) gather64(di, words, hn::Add(xp[c & 1], yzp[c >> 1]), w0[c], w1[c]);
                }
                for (int c = 0; c < 8; ++c) {
                    const VI code = hn::BitCast(di, hn::ShiftRight<16>(hn::BitCast(du, w1[c])));
                    v8[c] = hn::Mul(hn::ConvertTo(df, code), inv_value_scale);
                    if (has_nan) v8[c] = hn::IfThenElse(hn::RebindMask(df, hn::Eq(code, nan_code)), hn::Set(df, std::numeric_limits<float>::quiet_NaN()), v8[c]);
                }
                const VF v00 = lerp(v8[0], v8[1], f[0]), v10 = lerp(v8[2], v8[3], f[0]);
                const VF v01 = lerp(v8[4], v8[5], f[0]), v11 = lerp(v8[6], v8[7], f[0]);
                const VF value = lerp(lerp(v00, v10, f[1]), lerp(v01, v11, f[1]), f[2]);
                VF e[4];
                // Pre-integrated: the segment from sample kc-1 to kc, its front value carried over from
                // the lane's last sample or, after a refill or a skip, computed here with the same
                // arithmetic as a sample (so skipping changes no bit).
                auto classify_segment = [&]() {
                    const auto smp = hn::RebindMask(di, sample);
                    const VF kcf = hn::ConvertTo(df, kc), half = hn::Set(df, 0.5f);
                    // The value at fractional sample index kk, for the lanes of `m`: the arithmetic of
                    // a sample, cell indices clamped to the data box (see the scalar loop).
                    auto value_at = [&](VF kk, decltype(smp) m) {
                        const VF tf = hn::MulAdd(kk, vdt, t0);
                        VI fl[3];
                        VF ff3[3];
                        for (int a = 0; a < 3; ++a) {
                            const VF p = hn::MulAdd(tf, d[a], o[a]);
                            const VF q = hn::Min(hn::Max(p, zero), pmax[a]);
                            const VI g = hn::Min(trunc_in_range(di, q), cmax[a]);
                            const VI l = hn::Min(hn::Max(hn::Sub(g, lo[a]), hn::Zero(di)), lmax[a]);
                            ff3[a] = hn::Sub(q, hn::ConvertTo(df, hn::Add(l, lo[a])));
                            fl[a] = hn::IfThenElseZero(m, l);
                        }
                        const VI fx[2] = {part(0, fl[0]), part(0, hn::Add(fl[0], up[0]))};
                        const VI y0 = part(1, fl[1]), y1 = part(1, hn::Add(fl[1], up[1]));
                        const VI z0 = part(2, fl[2]), z1 = part(2, hn::Add(fl[2], up[2]));
                        const VI fyz[4] = {hn::Add(y0, z0), hn::Add(y1, z0), hn::Add(y0, z1), hn::Add(y1, z1)};
                        VF fv[8];
                        for (int c = 0; c < 8; ++c) {
                            const VI idx = hn::Add(hn::ShiftLeft<1>(hn::Add(fx[c & 1], fyz[c >> 1])), hn::Set(di, 1));
                            const VI code = hn::BitCast(di, hn::ShiftRight<16>(hn::BitCast(du, hn::GatherIndex(di, words32, idx))));
                            fv[c] = hn::Mul(hn::ConvertTo(df, code), inv_value_scale);
                            if (has_nan) fv[c] = hn::IfThenElse(hn::RebindMask(df, hn::Eq(code, nan_code)), hn::Set(df, std::numeric_limits<float>::quiet_NaN()), fv[c]);
                        }
                        const VF f00 = lerp(fv[0], fv[1], ff3[0]), f10 = lerp(fv[2], fv[3], ff3[0]);
                        const VF f01 = lerp(fv[4], fv[5], ff3[0]), f11 = lerp(fv[6], fv[7], ff3[0]);
                        return lerp(lerp(f00, f10, ff3[1]), lerp(f01, f11, ff3[1]), ff3[2]);
                    };
                    // A ray's first sample (k = 0) is its own front, its last its own back.
                    const auto first = hn::Eq(kc, hn::Zero(di));
                    const auto need = hn::AndNot(first, hn::And(smp, hn::Ne(pk, hn::Sub(kc, hn::Set(di, 1)))));
                    VF front = pv;
                    if (!hn::AllFalse(di, need)) front = hn::IfThenElse(hn::RebindMask(df, need), value_at(hn::Sub(kcf, half), need), pv);
                    front = hn::IfThenElse(hn::RebindMask(df, first), value, front);
                    const auto at_end = hn::Eq(kc, last);
                    const VF back = hn::IfThenElse(hn::RebindMask(df, at_end), value, value_at(hn::Add(kcf, half), hn::AndNot(at_end, smp)));
                    pv = hn::IfThenElse(sample, back, pv);
                    pk = hn::IfThenElse(smp, kc, pk);
                    const auto finite = hn::And(hn::And(hn::Eq(back, back), hn::Eq(front, front)), hn::Eq(value, value));
                    // Two half segments (see the scalar loop), composited front to back.
                    auto lookup = [&](VF va, VF vb, VF out[4]) {
                        const VF xf = hn::Mul(hn::Min(hn::Max(hn::IfThenElseZero(finite, va), zero), one), p_scale);
                        const VF xb = hn::Mul(hn::Min(hn::Max(hn::IfThenElseZero(finite, vb), zero), one), p_scale);
                        const VI fi = hn::Min(trunc_in_range(di, xf), p_last), bi = hn::Min(trunc_in_range(di, xb), p_last);
                        const VF wf = hn::Sub(xf, hn::ConvertTo(df, fi)), wb = hn::Sub(xb, hn::ConvertTo(df, bi));
                        // Entries (fi, bi), (fi, bi+1) and the next row's two: 64-bit words 2e .. 2e+3.
                        const VI w00 = hn::ShiftLeft<1>(hn::Add(hn::Mul(fi, p_n), bi)), w10 = hn::Add(w00, p_row);
                        VI q[2][4][2];  // [row][word][low, high]
                        for (int r = 0; r < 2; ++r)
                            for (int w = 0; w < 4; ++w) gather64(di, ptab, hn::Add(r ? w10 : w00, hn::Set(di, w)), q[r][w][0], q[r][w][1]);
                        for (int c = 0; c < 4; ++c) {
                            // Channel c is word c / 2 (entry bi) or 2 + c / 2 (entry bi+1), half c % 2.
                            auto at = [&](int r, int entry) { return hn::BitCast(df, q[r][2 * entry + c / 2][c % 2]); };
                            const VF e0 = lerp(at(0, 0), at(0, 1), wb), e1 = lerp(at(1, 0), at(1, 1), wb);
                            out[c] = lerp(e0, e1, wf);
                        }
                    };
                    VF h1[4], h2[4];
                    lookup(front, value, h1);
                    lookup(value, back, h2);
                    for (int c = 0; c < 4; ++c) e[c] = hn::MulAdd(hn::Sub(one, h1[3]), h2[c], h1[c]);
                    if (cs.nan_shows)
                        for (int c = 0; c < 4; ++c) {
                            const VF h = hn::Set(df, cs.nan_rgba[c]);
                            e[c] = hn::IfThenElse(finite, e[c], hn::MulAdd(hn::Set(df, 1.0f - cs.nan_rgba[3]), h, h));
                        }
                    return hn::And(hn::And(sample, hn::Or(finite, nan_lanes)), hn::Gt(e[3], zero));
                };
                auto classify_sample = [&]() {
                // NaN (a NaN or infinite voxel nearby) is transparent unless the map has a NaN colour.
                const auto finite = hn::Eq(value, value);
                const VF x = hn::Mul(hn::Min(hn::Max(hn::IfThenElseZero(finite, value), zero), one), lut_scale);
                const VI li = hn::Min(trunc_in_range(di, x), lut_last);
                const VF lf = hn::Sub(x, hn::ConvertTo(df, li));
                if constexpr (block_loads) {
                    // Entries li and li + 1: 32 neighbouring bytes a lane.
                    HWY_ALIGN std::int32_t at[max_lanes];
                    hn::Store(li, di, at);
                    const float* ptr[max_lanes];
                    for (std::size_t j = 0; j < N; ++j) ptr[j] = cs.lut + 4 * at[j];
                    VF t0[4], t1[4];
                    load_transposed(df, ptr, 0, t0);
                    load_transposed(df, ptr, 4, t1);
                    for (int c = 0; c < 4; ++c) e[c] = lerp(t0[c], t1[c], lf);
                } else {
                // Entries li and li + 1, each as two 64-bit words (r, g) and (b, a).
                const VI l2 = hn::ShiftLeft<1>(li);
                VI rg0, rg1, ba0, ba1, rg0h, rg1h, ba0h, ba1h;
                gather64(di, lut, l2, rg0, rg0h);
                gather64(di, lut, hn::Add(l2, hn::Set(di, 1)), ba0, ba0h);
                gather64(di, lut, hn::Add(l2, hn::Set(di, 2)), rg1, rg1h);
                gather64(di, lut, hn::Add(l2, hn::Set(di, 3)), ba1, ba1h);
                e[0] = lerp(hn::BitCast(df, rg0), hn::BitCast(df, rg1), lf);
                e[1] = lerp(hn::BitCast(df, rg0h), hn::BitCast(df, rg1h), lf);
                e[2] = lerp(hn::BitCast(df, ba0), hn::BitCast(df, ba1), lf);
                e[3] = lerp(hn::BitCast(df, ba0h), hn::BitCast(df, ba1h), lf);
                }
                if (cs.nan_shows)  // NaN lanes take the NaN colour
                    for (int c = 0; c < 4; ++c) e[c] = hn::IfThenElse(finite, e[c], hn::Set(df, cs.nan_rgba[c]));
                return hn::And(hn::And(sample, hn::Or(finite, nan_lanes)), hn::Gt(e[3], zero));
                };
                const auto contributes = preint ? classify_segment() : classify_sample();
                if (hn::AllFalse(df, contributes)) continue;

                if (cs.shaded) {
                    VF gw[3];
                    if (cs.gradients_from_values) {
                        // The derivative of the trilinear interpolant, from the 8 values read.
                        const VF zero_v = hn::Zero(df);
                        gw[0] = ox ? lerp(lerp(hn::Sub(v8[1], v8[0]), hn::Sub(v8[3], v8[2]), f[1]), lerp(hn::Sub(v8[5], v8[4]), hn::Sub(v8[7], v8[6]), f[1]), f[2]) : zero_v;
                        gw[1] = oy ? lerp(lerp(hn::Sub(v8[2], v8[0]), hn::Sub(v8[3], v8[1]), f[0]), lerp(hn::Sub(v8[6], v8[4]), hn::Sub(v8[7], v8[5]), f[0]), f[2]) : zero_v;
                        gw[2] = oz ? lerp(lerp(hn::Sub(v8[4], v8[0]), hn::Sub(v8[5], v8[1]), f[0]), lerp(hn::Sub(v8[6], v8[2]), hn::Sub(v8[7], v8[3]), f[0]), f[1]) : zero_v;
                        for (int a = 0; a < 3; ++a) gw[a] = hn::Mul(gw[a], inv_sp[a]);
                    } else {
                        VF g[3][8];
                        // Unrolled for the same reason as the corner rows: B/A 0.987-0.994.
#if defined(__clang__)
#pragma clang loop unroll(full)
#endif
                        for (int c = 0; c < 8; ++c) {
                            g[0][c] = half_lo(df, w0[c]);
                            g[1][c] = half_hi(df, w0[c]);
                            g[2][c] = half_lo(df, w1[c]);
                        }
                        for (int a = 0; a < 3; ++a) {
                            const VF g00 = lerp(g[a][0], g[a][1], f[0]), g10 = lerp(g[a][2], g[a][3], f[0]);
                            const VF g01 = lerp(g[a][4], g[a][5], f[0]), g11 = lerp(g[a][6], g[a][7], f[0]);
                            gw[a] = hn::Mul(lerp(lerp(g00, g10, f[1]), lerp(g01, g11, f[1]), f[2]), inv_sp[a]);
                        }
                    }
                    const VF len2 = hn::MulAdd(gw[2], gw[2], hn::MulAdd(gw[1], gw[1], hn::Mul(gw[0], gw[0])));
                    const auto lit = hn::Gt(len2, hn::Set(df, 1e-12f));
                    const VF dot = hn::MulAdd(gw[2], light[2], hn::MulAdd(gw[1], light[1], hn::Mul(gw[0], light[0])));
                    const VF ndl = hn::IfThenElseZero(lit, hn::Div(hn::Abs(dot), hn::Sqrt(hn::IfThenElse(lit, len2, one))));
                    const VF diffuse = hn::IfThenElse(lit, hn::MulAdd(diffuse_k, ndl, ambient), hn::Add(ambient, diffuse_k));
                    // ndl^32 only above 0.25, where it cannot go subnormal (see the scalar loop). The
                    // powers are taken of max(ndl, 0.25): the lanes below are masked off anyway, and
                    // their own powers went subnormal (a hundred cycles an operation): 8 % of the
                    // default scene's ray cast (Zen 5 VM, session 8). Max gives ndl itself above
                    // 0.25, so no bit changes.
                    const VF sb = hn::Max(ndl, hn::Set(df, 0.25f));
                    const VF s2 = hn::Mul(sb, sb), s4 = hn::Mul(s2, s2), s8 = hn::Mul(s4, s4), s16 = hn::Mul(s8, s8);
                    const VF spec = hn::IfThenElseZero(hn::And(lit, hn::Gt(ndl, hn::Set(df, 0.25f))),
                                                       hn::Mul(hn::Mul(specular_k, hn::Mul(s16, s16)), e[3]));
                    for (int c = 0; c < 3; ++c) e[c] = hn::Min(hn::MulAdd(e[c], diffuse, spec), e[3]);
                }
                const VF w = hn::IfThenElseZero(contributes, hn::Sub(one, acc[3]));
                for (int c = 0; c < 4; ++c) acc[c] = hn::MulAdd(w, e[c], acc[c]);
            }
        }
    };
    if (walk) {
        walked.reserve(walk_chunk_rays);
        while (!stream_done) {
            walk_chunk(cs, rays, walked, runs, stream_done);
            run_at = runs.data();
            run_words = reinterpret_cast<const std::int32_t*>(runs.data());
            next_ray = 0;
            exhausted = false;
            if (prefetch)
                march(std::true_type(), std::true_type());
            else
                march(std::true_type(), std::false_type());
        }
    } else {
        if (prefetch)
            march(std::false_type(), std::true_type());
        else
            march(std::false_type(), std::false_type());
    }
    HWY_ALIGN std::int32_t sk[max_lanes];
    hn::Store(skipped_v, di, sk);
    for (std::size_t j = 0; j < N; ++j) n_skipped += static_cast<std::uint64_t>(sk[j]);
    stats.rays = n_rays;
    stats.samples = n_samples;
    stats.skipped = n_skipped;
    stats.stopped = rays.stopped;
    stats.setup_mismatches = rays.mismatches;
    return stats;
}

render_stats cast_scalar_here(const cast_setup& cs) { return cast_scalar(cs); }

}  // namespace tvvr::render::detail::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace tvvr::render::detail {
HWY_EXPORT(cast_simd);
HWY_EXPORT(cast_scalar_here);

render_stats dispatch_simd(const cast_setup& cs) { return HWY_DYNAMIC_DISPATCH(cast_simd)(cs); }
render_stats dispatch_scalar(const cast_setup& cs) { return HWY_DYNAMIC_DISPATCH(cast_scalar_here)(cs); }
}  // namespace tvvr::render::detail
#endif
