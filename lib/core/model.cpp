// SurfaceModel helpers: overall bounds and a brute-force field for tests and tools.
#include "fluidray/model.hpp"
#include "fluidray/names.hpp"
#include <Eigen/LU>

namespace fluidray {

const char* scaling_fit_name(ScalingFit f) noexcept {
    return name_of(f); // the one table, include/fluidray/names.hpp
}

AABB SurfaceModel::bounds_all() const {
    AABB b;
    for (const auto& k : bounds)
        b.extend(k);
    for (std::size_t i = 0; i < inner_centre.size(); ++i) {
        const Eigen::Vector3f r = Eigen::Vector3f::Constant(inner_radius[i]);
        b.extend(inner_centre[i] - r);
        b.extend(inner_centre[i] + r);
    }
    return b;
}

double field_brute_force(const SurfaceModel& m, const Eigen::Vector3d& x) {
    double phi = 0.0;
    for (std::size_t i = 0; i < m.thick_count(); ++i) {
        const Eigen::Vector3d r = x - m.centre[i].cast<double>();
        const double q = (m.G[i].cast<double>() * r).norm();
        phi += static_cast<double>(m.coeff[i]) * kernel_profile(q);
    }
    return phi;
}

} // namespace fluidray
