// The camera as the command line gives it: the currency render, composite and output share.
#pragma once

#include <array>
#include <optional>

namespace tvvr {

// What --azimuth, --elevation, --distance, --fov, --ortho, --image and --orbit set; render/
// resolves it into rays (render::make_camera), output/ records it in each frame's header.
// z is up; azimuth turns about z from the +x axis, elevation lifts the eye above the xy plane.
// The defaults show the whole volume obliquely.
struct camera_params {
    double azimuth_deg = 35.0;
    double elevation_deg = 25.0;
    double distance = 2.0;  // eye to volume centre, in volume diagonals
    double fov_deg = 30.0;  // vertical field of view; with ortho it sets the view height at `distance`
    bool ortho = false;
    int width = 256, height = 256;
    double orbit_deg_per_frame = 0.0;  // added to the azimuth once per frame index
    // The focal point in world coordinates (origin + voxel index times spacing, as ParaView's
    // CameraFocalPoint); unset: the centre of the first step's world box.
    // The eye sits `distance` diagonals from it, in the direction azimuth and elevation give.
    std::optional<std::array<double, 3>> focus;
    // View-up hint in world units; the view up is its part orthogonal to the view direction
    // (ParaView's ViewUp). Along the view direction it falls back to +y, then +z.
    std::array<double, 3> up{0, 0, 1};
    double roll_deg = 0.0;  // turns the view up about the view direction, as VTK's Roll(angle)
    double zoom = 1.0;      // divides the view angle (perspective) or the view height (ortho), as ParaView's Zoom
};

}  // namespace tvvr
