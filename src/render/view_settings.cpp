// The checks of a run's view settings that need no volume.
#include "render/view_settings.hpp"

#include <cmath>
#include <cstdio>
#include <string>

#include "common/error.hpp"
#include "common/format_number.hpp"

namespace tvvr::render {

void check(const view_settings& v) {
    if (!(v.render.step_voxels > 0 && v.render.step_voxels <= 64))
        throw tvvr::error("--step: the sample distance must be in (0, 64] voxels");
    if (!(v.render.ert > 0 && v.render.ert <= 1)) throw tvvr::error("--ert: the termination opacity must be in (0, 1]");
    if (v.range && v.range_scope == range_mode::per_step) throw tvvr::error("--range: per-step or lo,hi, not both");
    if (v.range_scope == range_mode::per_step && v.transfer_function.placement == tf_placement::preset_range)
        throw tvvr::error("--range per-step cannot go with --tf-range preset: the colour map's data values would land "
                          "somewhere else in every frame; use --tf-range data");
    const camera_params& c = v.camera;
    if (!v.camera_path.empty() && c.orbit_deg_per_frame != 0)
        throw tvvr::error("--orbit cannot go with --camera-path (give the azimuth in the path)");
    if (!std::isfinite(c.azimuth_deg)) throw tvvr::error("--azimuth: must be a finite number of degrees");
    if (!std::isfinite(c.elevation_deg)) throw tvvr::error("--elevation: must be a finite number of degrees");
    if (!std::isfinite(c.distance)) throw tvvr::error("--distance: must be finite");
    if (!(c.distance > 0)) throw tvvr::error("--distance " + format_g(c.distance) + ": must be positive");
    if (!(c.fov_deg > 0 && c.fov_deg < 180))
        throw tvvr::error("--fov " + format_g(c.fov_deg) + ": the field of view must lie in (0, 180) degrees");
    const auto& u = c.up;
    if (u[0] == 0 && u[1] == 0 && u[2] == 0) throw tvvr::error("--up 0,0,0: must not be zero");
    if (!std::isfinite(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]))
        throw tvvr::error("--up " + format_g(u[0]) + "," + format_g(u[1]) + "," + format_g(u[2]) + ": its length overflows a double");
    if (!(c.zoom > 0 && std::isfinite(c.zoom))) throw tvvr::error("--zoom " + format_g(c.zoom) + ": must be positive and finite");
    if (!std::isfinite(c.roll_deg)) throw tvvr::error("--roll: must be a finite number of degrees");
    if (!std::isfinite(c.orbit_deg_per_frame)) throw tvvr::error("--orbit: must be a finite number of degrees");
}

}  // namespace tvvr::render
