// Colour spaces a colour map interpolates in, as ParaView's colour transfer function does.
#pragma once

#include <array>
#include <string>

namespace tvvr::render {

using rgb = std::array<double, 3>;  // straight (not premultiplied) sRGB components in [0, 1]

// ParaView's "ColorSpace" of a colour map. Interpolation between two colour points happens in
// this space; the result is converted back to RGB.
enum class colour_space {
    rgb,        // componentwise in RGB
    hsv,        // in HSV, the hue the short way round the circle (VTK's HSVWrap, on by default)
    lab,        // in CIELAB (sRGB with its transfer curve, D65 white), ParaView's "Lab" and "CIELAB"
    diverging,  // Moreland's diverging interpolation in Msh: through white when two saturated ends differ in hue
    step,       // piecewise constant: a segment takes the colour of its right point, as VTK's "Step"
};

// The space named by ParaView's "ColorSpace" text; `where` (the file) starts the error's message.
// Throws tvvr::error naming the space and the ones tvvr knows.
colour_space parse_colour_space(const std::string& name, const std::string& where);
const char* colour_space_name(colour_space s);

// The colour a fraction `s` in [0, 1] of the way from `a` to `b`, interpolated in `space`.
rgb interpolate(colour_space space, const rgb& a, const rgb& b, double s);

// Conversions used by interpolate, exposed for tests.
std::array<double, 3> rgb_to_lab(const rgb& c);
rgb lab_to_rgb(const std::array<double, 3>& lab);

}  // namespace tvvr::render
