// The SIMD kernel's walk: rays through the macro cells, in lanes, into runs of samples in visible
// cells, before the march (raycast_simd.cpp) takes those samples only.
// Included once per Highway target by raycast_simd.cpp.
#if defined(TVVR_RENDER_RAYCAST_WALK_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef TVVR_RENDER_RAYCAST_WALK_INL_H_
#undef TVVR_RENDER_RAYCAST_WALK_INL_H_
#else
#define TVVR_RENDER_RAYCAST_WALK_INL_H_
#endif

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include "render/raycast_rays-inl.hpp"
#include "render/raycast_scalar-inl.hpp"
#include <hwy/highway.h>

HWY_BEFORE_NAMESPACE();
namespace tvvr::render::detail::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// A ray after the walk: its set-up, its pixel and its visible runs, runs[first .. first + count).
struct walked_ray {
    ray_run s;
    std::int32_t pixel, first, count;
};
struct sample_run {
    std::int32_t lo, hi;  // samples lo..hi, all in visible macro cells
};

// Rays a walk takes at a time: the walk's records and the march over them stay in L2 (about
// 300 KiB) however large the image.
constexpr std::size_t walk_chunk_rays = 4096;

// Walks the next walk_chunk_rays rays of the stream into walked (their set-up, pixel and runs)
// and runs; stream_done when the stream has no more. Every entry into a macro cell is the scalar
// loop's (raycast_scalar-inl.hpp): the entry sample's cell from its position (the same operations
// as the march's), the cell's last sample from its exit face, and its visibility; so the runs hold
// exactly the samples the scalar loop takes, before early ray termination.
inline void walk_chunk(const cast_setup& cs, ray_stream& rays, std::vector<walked_ray>& walked,
                       std::vector<sample_run>& runs, bool& stream_done) {
    const hn::ScalableTag<float> df;
    const hn::RebindToSigned<decltype(df)> di;
    using VF = hn::Vec<decltype(df)>;
    using VI = hn::Vec<decltype(di)>;
    constexpr std::size_t max_lanes = HWY_MAX_BYTES / sizeof(float);
    const std::size_t N = hn::Lanes(df);
    const std::size_t refill_at = std::max<std::size_t>(N / 4, 1);
    const brick& b = *cs.b;
    const dims3 D = b.volume_dims;
    const VF zero = hn::Zero(df), one = hn::Set(df, 1.0f);
    const VF pmax[3] = {hn::Set(df, float(D.x - 1)), hn::Set(df, float(D.y - 1)), hn::Set(df, float(D.z - 1))};
    const VI cmax[3] = {hn::Set(di, std::max<std::int32_t>(int(D.x) - 2, 0)), hn::Set(di, std::max<std::int32_t>(int(D.y) - 2, 0)),
                        hn::Set(di, std::max<std::int32_t>(int(D.z) - 2, 0))};
    const VI lo[3] = {hn::Set(di, int(b.data_box.lo[0])), hn::Set(di, int(b.data_box.lo[1])), hn::Set(di, int(b.data_box.lo[2]))};
    const VI cells0 = hn::Set(di, int(b.cells[0])), cells1 = hn::Set(di, int(b.cells[1]));
    const float dt = static_cast<float>(cs.step);
    const VF vdt = hn::Set(df, dt), inv_dt = hn::Set(df, 1.0f / dt);
    const float cw = static_cast<float>(std::int64_t{1} << brick::cell_shift);
    walked.clear();
    runs.clear();
    if (cs.all_visible) {  // every entry would be visible: one run, the owned samples
        while (walked.size() < walk_chunk_rays) {
            walked_ray& r = walked.emplace_back();
            if (!rays.next(r.s, r.pixel)) {
                walked.pop_back();
                stream_done = true;
                return;
            }
            r.first = static_cast<std::int32_t>(runs.size());
            r.count = 1;
            runs.push_back({r.s.ka, r.s.kb});
        }
        return;
    }
    {
        // Each step of a lane's walk depends on its previous one (the next entry is the last
        // cell's exit): G independent packets of lanes walk in one loop, to overlap the chains.
        constexpr std::size_t G = 2;  // 1: 2.12 ms a 256^2 frame, 2: 1.86, 3: 1.92, 4: 1.89 (AVX3)
        constexpr std::size_t W = G * max_lanes;
        constexpr int slots = 4;
        struct {
            HWY_ALIGN float o[3][W], d[3][W], inv_d[3][W], never[3][W], face[3][W];
            HWY_ALIGN float t0[W];
            // The current run rs..re (rs < 0: none yet; re = -2 matches no k - 1).
            HWY_ALIGN std::int32_t k[W], kb[W], ray[W], rs[W], re[W];
            // A lane's completed runs not yet in lane_runs: slots 0 .. cnt - 1 (see entry).
            HWY_ALIGN std::int32_t cnt[W], slot_rs[slots][W], slot_re[slots][W];
        } w;
        std::vector<sample_run> lane_runs[W];  // (not thread_local: see cast_simd)
        const std::size_t NW = G * N;
        bool done_all = false;
        for (std::size_t j = 0; j < NW; ++j) {
            w.ray[j] = -1;
            w.k[j] = 1;
            w.kb[j] = 0;
            w.rs[j] = -1;
            w.re[j] = -2;
            w.cnt[j] = 0;
            lane_runs[j].clear();
        }
        // Lanes whose ray is done (k past kb; idle lanes too): their runs go out, and they take
        // the stream's next rays. Only those lanes are visited (their mask bits, lowest first):
        // a scan of every lane with an unpredictable branch each had been 45 % of the walk's
        // profile (the entries the rest); visiting the finished ones only, the ray cast was 2-3 %
        // faster (Zen 5 VM, session 7). This lambda and `entry` are forced inline (HWY_ATTR gives
        // a lambda the target's instruction set): out of line, each call reloaded every captured
        // reference and realigned the stack; inlined, the ray cast was 1.7 % faster for each, once
        // the entry's branch was gone (session 9; with it, the entry inlined had been 1 % slower).
        auto refill_walk = [&]() HWY_ATTR __attribute__((always_inline)) {
            bool any = false;
            for (std::size_t g = 0; g < G; ++g) {
                const std::size_t o0 = g * N;
                const auto finished = hn::Gt(hn::Load(di, w.k + o0), hn::Load(di, w.kb + o0));
                std::uint64_t m = lane_bits(di, finished);
                any = any || m != all_lane_bits(di);
                for (; m != 0; m &= m - 1) {
                    const std::size_t j = o0 + static_cast<std::size_t>(__builtin_ctzll(m));
                    if (w.ray[j] >= 0) {
                        walked_ray& r = walked[static_cast<std::size_t>(w.ray[j])];
                        // Its runs in order, straight into the chunk's: those moved from full
                        // slots, the slots, the last (through lane_runs every time: 1.7 % slower).
                        r.first = static_cast<std::int32_t>(runs.size());
                        if (!lane_runs[j].empty()) {
                            runs.insert(runs.end(), lane_runs[j].begin(), lane_runs[j].end());
                            lane_runs[j].clear();
                        }
                        for (int s = 0; s < w.cnt[j]; ++s) runs.push_back({w.slot_rs[s][j], w.slot_re[s][j]});
                        if (w.rs[j] >= 0) runs.push_back({w.rs[j], w.re[j]});
                        r.count = static_cast<std::int32_t>(runs.size()) - r.first;
                        w.cnt[j] = 0;
                        w.ray[j] = -1;
                    }
                    if (!done_all && walked.size() == walk_chunk_rays) done_all = true;
                    if (done_all) continue;
                    // The stream sets the ray up in its slot (a copy from the scalar stores
                    // just made stalls store forwarding).
                    walked_ray& r = walked.emplace_back();
                    if (rays.next(r.s, r.pixel)) {
                        const ray_run& s = r.s;
                        w.ray[j] = static_cast<std::int32_t>(walked.size() - 1);
                        w.k[j] = s.ka;
                        w.kb[j] = s.kb;
                        w.rs[j] = -1;
                        w.re[j] = -2;
                        w.t0[j] = s.t0;
                        for (int a = 0; a < 3; ++a) {
                            w.o[a][j] = s.o[a];
                            w.d[a][j] = s.d[a];
                        }
                        any = true;
                    } else {
                        walked.pop_back();
                        done_all = stream_done = true;
                    }
                }
            }
            return any;
        };
        // One entry of packet g's lanes: the entry sample's cell (the march's arithmetic, so
        // the same cell), the last sample before the ray leaves it, and whether the table
        // shows anything in it. A visible cell right after a visible one extends the lane's
        // run; after an invisible one (or first) it starts a new run, and the previous run is
        // complete. Returns the lanes still walking before this entry.
        auto entry = [&](std::size_t g, VI& k, VI& rs, VI& re, VI& cnt) HWY_ATTR __attribute__((always_inline)) {
            const std::size_t o0 = g * N;
            const VI kb = hn::Load(di, w.kb + o0);
            const auto active = hn::AndNot(hn::Gt(k, kb), hn::Gt(hn::Load(di, w.ray + o0), hn::Set(di, -1)));
            const VF t0 = hn::Load(df, w.t0 + o0);
            const VF t = hn::MulAdd(hn::ConvertTo(df, k), vdt, t0);
            VI i[3];
            for (int a = 0; a < 3; ++a) {
                const VF p = hn::MulAdd(t, hn::Load(df, w.d[a] + o0), hn::Load(df, w.o[a] + o0));
                const VF q = hn::Min(hn::Max(p, zero), pmax[a]);
                const VI ii = hn::Min(trunc_in_range(di, q), cmax[a]);
                i[a] = hn::IfThenElseZero(active, hn::Sub(ii, lo[a]));
            }
            const VI c = hn::Add(hn::ShiftRight<brick::cell_shift>(i[0]),
                                 hn::Mul(cells0, hn::Add(hn::ShiftRight<brick::cell_shift>(i[1]),
                                                         hn::Mul(cells1, hn::ShiftRight<brick::cell_shift>(i[2])))));
            VF t_exit = hn::Set(df, std::numeric_limits<float>::infinity());
            for (int a = 0; a < 3; ++a) {
                const VF fc = hn::Add(hn::ConvertTo(df, hn::ShiftLeft<brick::cell_shift>(hn::ShiftRight<brick::cell_shift>(i[a]))),
                                      hn::Load(df, w.face[a] + o0));
                t_exit = hn::Min(t_exit, hn::Add(hn::Mul(fc, hn::Load(df, w.inv_d[a] + o0)), hn::Load(df, w.never[a] + o0)));
            }
            const VF kf = hn::Min(hn::Floor(hn::Mul(hn::Sub(t_exit, t0), inv_dt)), hn::ConvertTo(df, kb));
            const VI k_exit = hn::Max(k, trunc_in_range(di, kf));
            const VI vis = hn::GatherIndex(di, cs.visible, hn::IfThenElseZero(active, c));
            const auto seen = hn::And(active, hn::Ne(vis, hn::Zero(di)));
            const auto fresh = hn::AndNot(hn::Eq(re, hn::Sub(k, hn::Set(di, 1))), seen);
            // A lane completes a run when it starts one after an earlier: the run goes into the
            // lane's next slot by masked stores, with no branch. Before, a branch on any lane
            // completing one (about 10 000 of the default scene's 24 000 entries have one, so
            // either way) waited on the visibility gather and pushed the runs lane by lane: the
            // slots made the ray cast 2.4 % faster (Zen 5 VM, session 9). A lane with all its
            // slots full (a ray with more than 4 runs before its last) moves them to lane_runs.
            const auto flush = hn::And(fresh, hn::Gt(rs, hn::Set(di, -1)));
            for (int s = 0; s < slots; ++s) {
                const auto at = hn::And(flush, hn::Eq(cnt, hn::Set(di, s)));
                hn::BlendedStore(rs, at, di, w.slot_rs[s] + o0);
                hn::BlendedStore(re, at, di, w.slot_re[s] + o0);
            }
            cnt = hn::Sub(cnt, hn::VecFromMask(di, flush));
            const auto full = hn::Eq(cnt, hn::Set(di, slots));
            if (HWY_UNLIKELY(!hn::AllFalse(di, full))) {
                for (std::uint64_t m = lane_bits(di, full); m != 0; m &= m - 1) {
                    const auto j = o0 + static_cast<std::size_t>(__builtin_ctzll(m));
                    for (int s = 0; s < slots; ++s) lane_runs[j].push_back({w.slot_rs[s][j], w.slot_re[s][j]});
                }
                cnt = hn::IfThenZeroElse(full, cnt);
            }
            rs = hn::IfThenElse(fresh, k, rs);
            re = hn::IfThenElse(seen, k_exit, re);
            k = hn::IfThenElse(active, hn::Add(k_exit, hn::Set(di, 1)), k);
            return active;
        };
        const VF inf = hn::Set(df, std::numeric_limits<float>::infinity()), v_cw = hn::Set(df, cw);
        while (refill_walk()) {
            // The rays' constants of the cell exit, per lane as the scalar loop computes them
            // per ray (IEEE division: the same bits): 1 / d (0 where d = 0), +inf for an axis
            // the ray runs parallel to, and the exit face's offset.
            for (std::size_t j = 0; j < NW; j += N)
                for (int a = 0; a < 3; ++a) {
                    const VF dv = hn::Load(df, w.d[a] + j), ov = hn::Load(df, w.o[a] + j);
                    const auto nz = hn::Ne(dv, zero);
                    hn::Store(hn::IfThenElseZero(nz, hn::Div(one, hn::IfThenElse(nz, dv, one))), df, w.inv_d[a] + j);
                    hn::Store(hn::IfThenZeroElse(nz, inf), df, w.never[a] + j);
                    const VF lo_f = hn::Set(df, static_cast<float>(b.data_box.lo[a]));
                    hn::Store(hn::Sub(hn::Add(lo_f, hn::IfThenElseZero(hn::Gt(dv, zero), v_cw)), ov), df, w.face[a] + j);
                }
            VI k[G], rs[G], re[G], cnt[G];
            for (std::size_t g = 0; g < G; ++g) {
                cnt[g] = hn::Load(di, w.cnt + g * N);
                k[g] = hn::Load(di, w.k + g * N);
                rs[g] = hn::Load(di, w.rs + g * N);
                re[g] = hn::Load(di, w.re + g * N);
            }
            for (;;) {
                std::size_t idle = 0;
                for (std::size_t g = 0; g < G; ++g) idle += N - hn::CountTrue(di, entry(g, k[g], rs[g], re[g], cnt[g]));
                // (an idle lane's entry changes nothing: its k stays past kb)
                if (done_all ? idle == NW : idle >= G * refill_at) break;
            }
            for (std::size_t g = 0; g < G; ++g) {
                hn::Store(cnt[g], di, w.cnt + g * N);
                hn::Store(k[g], di, w.k + g * N);
                hn::Store(rs[g], di, w.rs + g * N);
                hn::Store(re[g], di, w.re + g * N);
            }
        }
    }
}

}  // namespace tvvr::render::detail::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#endif  // include guard
