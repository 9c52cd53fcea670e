// render/colormap.hpp — transfer functions (viridis, coolwarm, greyscale): tabulated colours,
// linearly interpolated over a value range.
#pragma once
#include "fluidray/render.hpp"
#include <Eigen/Core>

namespace fluidray {
namespace detail {

// Colour of `value` mapped through `map` over [lo, hi]; values outside are clamped, and an
// empty range (lo == hi) maps everything to the middle of the table.
Eigen::Vector3f colormap(Colormap map, float value, float lo, float hi);

} // namespace detail
} // namespace fluidray
