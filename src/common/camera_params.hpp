// The camera as the command line gives it: the currency render, composite and output share.
#pragma once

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
};

}  // namespace tvvr
