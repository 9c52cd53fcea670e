// render/camera.cpp — pinhole camera: ray generation and auto-framing of bounds.
#include "render/camera.hpp"
#include "fluidray/error.hpp"
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace fluidray {
namespace detail {

PinholeRays::PinholeRays(const Camera& camera, int w, int h) : width(w), height(h) {
    if (!camera.eye.allFinite() || !camera.target.allFinite() || !camera.up.allFinite())
        throw Error(Stage::Render, "Camera: eye, target and up must be finite");
    if (!(camera.fov_deg > 0.0 && camera.fov_deg < 180.0))
        throw Error(Stage::Render,
                    "Camera: fov_deg must be in (0, 180), got " + std::to_string(camera.fov_deg));
    eye = camera.eye;
    const Eigen::Vector3d f = camera.target - camera.eye;
    if (!(f.norm() > 0.0)) throw Error(Stage::Render, "Camera: eye and target coincide");
    forward = f.normalized();
    Eigen::Vector3d r = forward.cross(camera.up);
    if (!(r.norm() > 1e-12 * camera.up.norm()) || !(camera.up.norm() > 0.0))
        throw Error(Stage::Render, "Camera: up is zero or parallel to the view direction");
    right = r.normalized();
    up = right.cross(forward);
    sy = std::tan(0.5 * camera.fov_deg * M_PI / 180.0);
    sx = sy * double(w) / double(h);
}

Eigen::Vector3d PinholeRays::direction(int x, int y) const {
    const double u = (2.0 * (x + 0.5) / width - 1.0) * sx;
    const double v = (1.0 - 2.0 * (y + 0.5) / height) * sy;
    return (forward + u * right + v * up).normalized();
}

} // namespace detail

Camera Camera::frame(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double aspect,
                     double fov_deg) {
    if (!lo.allFinite() || !hi.allFinite() || (hi - lo).minCoeff() < 0.0)
        throw Error(Stage::Render, "Camera::frame: bounds must be finite with lo <= hi");
    if (!(aspect > 0.0) || !(fov_deg > 0.0 && fov_deg < 180.0))
        throw Error(Stage::Render, "Camera::frame: aspect must be > 0 and fov_deg in (0, 180)");
    Camera c;
    c.fov_deg = fov_deg;
    c.up = Eigen::Vector3d(0, 1, 0);
    c.target = 0.5 * (lo + hi);
    // Oblique: from the front right and above (y up), the way fluid scenes are usually shown.
    const Eigen::Vector3d dir = Eigen::Vector3d(0.8, 0.55, 1.0).normalized();
    const Eigen::Vector3d forward = -dir;
    const Eigen::Vector3d right = forward.cross(c.up).normalized();
    const Eigen::Vector3d up = right.cross(forward);
    const double tan_v = std::tan(0.5 * fov_deg * M_PI / 180.0), tan_h = tan_v * aspect;
    // The nearest eye distance along `dir` at which all eight corners project inside the
    // frustum (tighter than the bounding sphere for long, flat tanks), plus a 5 % margin.
    double dist = 0.0, extent = (hi - lo).norm();
    if (!(extent > 0.0)) extent = 1.0;
    for (int k = 0; k < 8; ++k) {
        const Eigen::Vector3d p((k & 1) ? hi.x() : lo.x(), (k & 2) ? hi.y() : lo.y(),
                                (k & 4) ? hi.z() : lo.z());
        const Eigen::Vector3d r = p - c.target;
        const double x = r.dot(right), y = r.dot(up), z = r.dot(forward);
        dist =
            std::max({dist, std::abs(x) / tan_h - z, std::abs(y) / tan_v - z, -z + 0.05 * extent});
    }
    c.eye = c.target + 1.05 * dist * dir;
    return c;
}

} // namespace fluidray
