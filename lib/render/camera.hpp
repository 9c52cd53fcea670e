// render/camera.hpp — pinhole ray generation: one ray through each pixel centre, row 0 at the
// top, unit directions so that ray distance is depth.
#pragma once
#include "fluidray/render.hpp"
#include <Eigen/Core>

namespace fluidray {
namespace detail {

// Precomputed camera basis for one image size.
struct PinholeRays {
    Eigen::Vector3d eye, forward, right, up;
    double sx = 1.0, sy = 1.0; // half extents of the image plane at distance 1
    int width = 1, height = 1;

    PinholeRays(const Camera& camera, int width, int height);
    // Unit direction through the centre of pixel (x, y).
    Eigen::Vector3d direction(int x, int y) const;
};

} // namespace detail
} // namespace fluidray
