// The view resolved for one frame and one volume: the rays a camera_params casts in voxel space.
#pragma once

#include <array>

#include "common/camera_params.hpp"
#include "volume/box.hpp"

namespace tvvr::render {

using vec3 = std::array<double, 3>;

// One ray in voxel coordinates (voxel centres at integers): origin and unit direction, so
// the ray parameter t counts voxel lengths.
struct ray {
    vec3 origin, dir;
};

// A camera resolved for one frame and one volume. Everything is in voxel coordinates except
// `light`, which is a world direction like the gradients that shading uses (voxel * spacing).
struct camera {
    int width = 0, height = 0;
    bool ortho = false;
    dims3 dims;
    vec3 spacing{1, 1, 1};
    vec3 eye{};          // perspective: the eye; ortho: the centre of the image plane (behind the volume)
    vec3 pixel_dx{}, pixel_dy{};  // world-to-voxel mapped offsets of one pixel right and one pixel down
    vec3 corner{};       // perspective: eye-to-centre-of-pixel-(0,0) offset; ortho: pixel (0,0) on the image plane
    vec3 forward{};      // view direction, unit in voxel space
    vec3 light{};        // unit vector towards the headlight, world space
    camera_params params{};  // what it was made from
    int frame_index = 0;

    // The ray through the centre of pixel (px, py), row 0 at the top.
    ray ray_through(int px, int py) const;
};

// Angles beyond this many degrees are refused: past it a double no longer holds a degree's
// fraction, and an --orbit that large is a typo.
inline constexpr double max_azimuth_deg = 1e9;

// Where a grid's voxels sit in world space: voxel (i, j, k) at origin + (i, j, k) * spacing.
struct placement {
    dims3 dims;
    vec3 spacing{1, 1, 1};
    vec3 origin{0, 0, 0};
};

// The camera of frame `frame_index` over the grid `drawn`, with the view set up on the grid
// `framed`: the default focus is the centre of framed's world box, distances are in units of its
// diagonal, and p.focus is a world point (ParaView's CameraFocalPoint). The camera is thus fixed
// in world space whatever `drawn` is, and each step of a series whose spacing or origin changes
// is drawn where its own world box is. The orbit turns the azimuth by orbit_deg_per_frame per frame.
// Throws tvvr::error for a non-positive image size, a non-positive or infinite distance, spacing
// or fov outside (0, 180), and a NaN or infinite azimuth, elevation, orbit or focus (or an
// azimuth of this frame beyond max_azimuth_deg).
camera make_placed_camera(const camera_params& p, const placement& framed, const placement& drawn, int frame_index);
// One grid at origin 0, framed and drawn.
camera make_camera(const camera_params& p, dims3 dims, std::array<double, 3> spacing, int frame_index);

}  // namespace tvvr::render
