// Camera set-up: an orbit about a world point (the volume centre by default), mapped into the voxel
// space of the grid drawn.
#include "render/camera.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

#include "common/error.hpp"

// No fused multiply-adds anywhere in this file (they would be on targets whose baseline has FMA):
// the SIMD kernel sets up a row of rays with ray_through's operations one by one
// (raycast_simd.cpp), and must get the same bits.
#pragma STDC FP_CONTRACT OFF

namespace tvvr::render {
namespace {

vec3 operator+(vec3 a, vec3 b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
vec3 operator-(vec3 a, vec3 b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
vec3 operator*(double s, vec3 a) { return {s * a[0], s * a[1], s * a[2]}; }
double dot(vec3 a, vec3 b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
vec3 cross(vec3 a, vec3 b) { return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}; }
vec3 normalize(vec3 a) { return (1.0 / std::sqrt(dot(a, a))) * a; }
// A world direction in voxel units, and a world point in voxel coordinates.
vec3 to_voxel(vec3 w, vec3 spacing) { return {w[0] / spacing[0], w[1] / spacing[1], w[2] / spacing[2]}; }
vec3 to_voxel_point(vec3 w, const placement& g) { return to_voxel(w - g.origin, g.spacing); }
double rad(double deg) { return deg * std::numbers::pi / 180.0; }

std::string fmt_deg(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%g", v);
    return b;
}

}  // namespace

ray camera::ray_through(int px, int py) const {
    const double fx = px + 0.5, fy = py + 0.5;
    const vec3 offset = corner + fx * pixel_dx + fy * pixel_dy;
    if (ortho) return {offset, forward};
    return {eye, normalize(offset)};
}

camera make_camera(const camera_params& p, dims3 dims, std::array<double, 3> spacing, int frame_index) {
    const placement g{dims, spacing, {0, 0, 0}};
    return make_placed_camera(p, g, g, frame_index);
}

camera make_placed_camera(const camera_params& p, const placement& framed, const placement& drawn, int frame_index) {
    if (p.width < 1 || p.height < 1)
        throw error("image size " + std::to_string(p.width) + "x" + std::to_string(p.height) + ": need at least 1x1");
    // Every number that reaches the rays is finite and in range: a NaN or infinite one gave a
    // black frame with exit 0.
    {
        const double az = p.azimuth_deg + p.orbit_deg_per_frame * frame_index;
        if (!(std::abs(az) <= max_azimuth_deg))  // NaN fails too
            throw error("the azimuth of frame " + std::to_string(frame_index) + " is " + fmt_deg(az) +
                        " degrees: it must be finite and within +-1e9");
        if (!(std::abs(p.elevation_deg) <= max_azimuth_deg))
            throw error("the elevation is " + fmt_deg(p.elevation_deg) + " degrees: it must be finite and within +-1e9");
    }
    if (!(p.distance > 0 && std::isfinite(p.distance))) throw error("camera distance must be positive and finite");
    if (p.focus)
        for (double f : *p.focus)
            if (!std::isfinite(f)) throw error("focus must be finite");
    if (!(p.fov_deg > 0 && p.fov_deg < 180)) throw error("field of view must lie in (0, 180) degrees");
    if (!(p.zoom > 0 && std::isfinite(p.zoom))) throw error("zoom must be positive");
    if (!(std::isfinite(p.roll_deg))) throw error("roll must be finite");
    if (!(dot(p.up, p.up) > 0) || !std::isfinite(dot(p.up, p.up))) throw error("view up must be a non-zero vector");
    for (const placement* g : {&framed, &drawn}) {
        for (double s : g->spacing)
            if (!(s > 0)) throw error("voxel spacing must be positive");
        for (double o : g->origin)
            if (!std::isfinite(o)) throw error("volume origin must be finite");
        if (g->dims.x < 1 || g->dims.y < 1 || g->dims.z < 1) throw error("camera for an empty volume");
    }
    const dims3 dims = framed.dims;
    const vec3& spacing = framed.spacing;

    const vec3 extent{(dims.x - 1) * spacing[0], (dims.y - 1) * spacing[1], (dims.z - 1) * spacing[2]};
    // origin + half the extent: for origin 0 the same bits as half the extent.
    const vec3 centre = p.focus ? *p.focus : framed.origin + 0.5 * extent;
    double diagonal = std::sqrt(dot(extent, extent));
    if (diagonal == 0) diagonal = 1;  // a single voxel: any scale shows it

    const double az = rad(p.azimuth_deg + p.orbit_deg_per_frame * frame_index);
    const double el = rad(p.elevation_deg);
    const vec3 towards_eye{std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)};
    const vec3 eye = centre + (p.distance * diagonal) * towards_eye;
    const vec3 fwd = -1.0 * towards_eye;
    vec3 up_hint = normalize(p.up);
    // Looking along the hint: fall back to +y (then +z), as when looking straight down z.
    if (std::abs(dot(fwd, up_hint)) > 0.999) up_hint = {0, 1, 0};
    if (std::abs(dot(fwd, up_hint)) > 0.999) up_hint = {0, 0, 1};
    const vec3 right0 = normalize(cross(fwd, up_hint));
    const vec3 up0 = cross(right0, fwd);
    // Roll turns the view up towards the image's right by roll_deg, so the picture turns
    // counterclockwise: the sign of vtkCamera::Roll (tested against VTK's ViewUp).
    const double cr = std::cos(rad(p.roll_deg)), sr = std::sin(rad(p.roll_deg));
    const vec3 up = cr * up0 + sr * right0;
    const vec3 right = cr * right0 - sr * up0;

    // Half height of the view at the centre's distance; ortho uses it as the fixed view height
    // so that --ortho frames the volume like the perspective view does.
    // Zoom divides the view angle (perspective) or the view height (ortho), as ParaView's Zoom.
    const double half_h = p.ortho ? p.distance * diagonal * std::tan(rad(p.fov_deg) / 2) / p.zoom
                                  : p.distance * diagonal * std::tan(rad(p.fov_deg / p.zoom) / 2);
    const double aspect = static_cast<double>(p.width) / p.height;
    const double half_w = half_h * aspect;

    camera c;
    c.width = p.width;
    c.height = p.height;
    c.ortho = p.ortho;
    c.dims = drawn.dims;
    c.spacing = drawn.spacing;
    c.params = p;
    c.frame_index = frame_index;
    c.light = towards_eye;  // a headlight: light comes from the eye
    const vec3 dx = (2 * half_w / p.width) * right;
    const vec3 dy = (-2 * half_h / p.height) * up;  // row 0 at the top
    c.pixel_dx = to_voxel(dx, drawn.spacing);
    c.pixel_dy = to_voxel(dy, drawn.spacing);
    c.forward = normalize(to_voxel(fwd, drawn.spacing));
    if (p.ortho) {
        // The image plane sits at the eye; rays start there and run parallel to the view.
        const vec3 plane_corner = eye - half_w * right + half_h * up;
        c.eye = to_voxel_point(eye, drawn);
        c.corner = to_voxel_point(plane_corner, drawn);
    } else {
        const vec3 to_corner = (p.distance * diagonal) * fwd - half_w * right + half_h * up;
        c.eye = to_voxel_point(eye, drawn);
        c.corner = to_voxel(to_corner, drawn.spacing);
    }
    return c;
}

}  // namespace tvvr::render
