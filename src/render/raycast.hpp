// Ray casting of one brick into a partial image of the whole frame.
#pragma once

#include <atomic>

#include "common/image.hpp"
#include "common/names.hpp"
#include "render/brick.hpp"
#include "render/camera.hpp"
#include "render/transfer_function.hpp"

namespace tvvr::render {

struct render_options {
    double step_voxels = 1.0;  // sample distance along each ray, in voxel lengths
    bool shaded = true;        // Blinn-Phong from the init stage's gradients, a headlight
    double ert = 0.98;         // early ray termination: a ray stops at this opacity; 1 disables it
    // Which loop casts: the SIMD kernel (one ray per lane), or the scalar reference it is tested
    // against. Both run at the widest instruction set the CPU has (runtime dispatch).
    enum class kernel_kind { simd, scalar } kernel = kernel_kind::simd;
    // Where shading takes its gradient: the init stage's central differences (trilinearly
    // interpolated half floats of the voxel words), or the derivative of the trilinear
    // interpolant of the 8 values the sample already read (no more memory reads; a coarser,
    // cell-wise gradient). An experiment of issue 12 (docs/rendering.md); precomputed is the default.
    enum class gradient_source { precomputed, from_values } gradients = gradient_source::precomputed;
    bool skip_empty = true;  // macro-cell empty-space skipping (off only to test that it changes nothing)
    // Start each ray a deterministic fraction of a step in, a hash of the global pixel (the same in
    // every brick and for every P): trades the wood-grain rings of 1-voxel steps for fine noise.
    bool jitter = true;
    // Pre-integrated classification (preintegration.hpp): sample k stands for the ray segment from
    // sample k-1 to k, its colour and opacity looked up by both values in a 2-D table, so a
    // transfer function steeper than the step shows no slabs. Shading takes the back sample's
    // gradient. Bricks need the front sample's voxels: with the one-voxel ghost layer that holds for
    // steps up to one voxel; a brick that is not the whole volume refuses a longer step.
    bool preintegrated = false;
    int preint_table_size = 256;  // grid values a side of the table (docs/rendering.md measures it)
    // The pre-integration table of this call's map, built by the caller once for every brick that
    // uses the map (make_preint_table(tf, step_voxels / 2, preint_table_size): half segments); not
    // owned. Null: render_brick builds it for the call (tests, one-off renders).
    const struct preint_table* preint = nullptr;
    // Checked once per image row: when it reads true the call returns early with `stopped` set and
    // an incomplete image (SIGINT stops a long frame within a row's time). Not owned; may be null.
    const std::atomic<bool>* stop = nullptr;
    // Tests: the SIMD kernel also sets every ray up with the scalar code and counts the rays whose
    // run (samples, start, origin, direction) differs in any bit (render_stats::setup_mismatches).
    bool check_setup = false;
    // The SIMD kernel's march: walked runs or the march's own cell checks, both exactly the scalar
    // loop's samples; automatic picks by the brick and the map (raycast_simd.cpp). Tests force each.
    enum class simd_march { automatic, walked, direct } march = simd_march::automatic;
    // Whether the SIMD kernel prefetches each lane's corner rows a few samples ahead: automatic
    // does for bricks of linear order larger than the last-level cache (raycast_simd.cpp). A
    // prefetch changes no bit of the frame; tests force each.
    enum class simd_prefetch { automatic, on, off } prefetch = simd_prefetch::automatic;
};

// --sampling: the jitter and pre-integration switches of render_options as one choice.
enum class sampling_mode { plain, jitter, preintegrated, preintegrated_jitter };
inline constexpr enum_name<sampling_mode> sampling_names[] = {{sampling_mode::jitter, "jitter"},
                                                              {sampling_mode::preintegrated, "preintegrated"},
                                                              {sampling_mode::preintegrated_jitter, "preintegrated+jitter"},
                                                              {sampling_mode::plain, "plain"}};
inline sampling_mode sampling_of(const render_options& o) {
    return o.preintegrated ? (o.jitter ? sampling_mode::preintegrated_jitter : sampling_mode::preintegrated)
                           : (o.jitter ? sampling_mode::jitter : sampling_mode::plain);
}
inline void set_sampling(render_options& o, sampling_mode m) {
    o.jitter = m == sampling_mode::jitter || m == sampling_mode::preintegrated_jitter;
    o.preintegrated = m == sampling_mode::preintegrated || m == sampling_mode::preintegrated_jitter;
}

// What one call did, for the benchmark's samples per second.
struct render_stats {
    std::uint64_t rays = 0;     // rays that met this brick's owned region
    std::uint64_t samples = 0;  // samples interpolated (after empty-space skipping)
    std::uint64_t skipped = 0;  // samples passed over in empty macro cells
    bool stopped = false;       // render_options::stop was seen: the image is incomplete
    std::uint64_t setup_mismatches = 0;  // render_options::check_setup: rays set up differently
};

// Ray-casts the samples brick `b` owns into `out`, resized to the camera's frame and cleared.
// Sample k of a ray sits at t_k = t0 + k * step, t0 where the ray enters the whole volume box
// [0, dims-1]^3 (or at the eye, when it is inside), computed identically in every brick, and the
// brick takes exactly the samples whose position lies in its core (decompose.hpp's ownership
// rule), so compositing the partial images in visibility order gives the single-brick frame.
// Samples are composited front to back into premultiplied RGBA; pixels the brick does not touch
// stay (0, 0, 0, 0). Pure: no state outside the arguments.
render_stats render_brick(const brick& b, const camera& cam, const transfer_function& tf, const render_options& opt,
                          image& out);

}  // namespace tvvr::render
