// Robust symmetric 3x3 eigen-decomposition of the covariance of eq. 6–8, and the weighted
// covariance accumulator it is applied to (offsets relative to the particle, in units of h).
#pragma once
#include "fluidray/preprocess.hpp"
#include <Eigen/Core>
#include <cmath>

namespace fluidray::detail {

// C = R diag(sigma) R^T with sigma(0) >= sigma(1) >= sigma(2) >= 0 (tiny negative round-off
// is clamped to 0) and R a rotation (orthonormal columns, det +1). Returns false, leaving
// sigma = 0 and R = I, when C or the result is not finite. `Direct` is re-orthonormalised
// and falls back to the iterative solver when its result is not finite, because the closed
// form loses accuracy when eigenvalues (nearly) coincide.
bool symmetric_eigen(const Eigen::Matrix3d& C, EigenSolver solver, Eigen::Vector3d& sigma,
                     Eigen::Matrix3d& R);

// Weighted mean and covariance (eq. 6–7) in one pass. Callers add offsets relative to the
// particle itself and divided by its h, so the sums are O(1) whatever the coordinates or h:
// the one-pass form then loses nothing that matters (the smallest eigenvalues it perturbs by
// ~1e-16 are clamped to sigma_1/k_r anyway).
struct WeightedCovariance {
    double w = 0.0;
    Eigen::Vector3d s = Eigen::Vector3d::Zero();
    Eigen::Matrix3d ss = Eigen::Matrix3d::Zero();

    void add(const Eigen::Vector3d& u, double weight) {
        w += weight;
        s += weight * u;
        ss.noalias() += (weight * u) * u.transpose();
    }
    Eigen::Vector3d mean() const { return s / w; }
    Eigen::Matrix3d covariance() const {
        const Eigen::Vector3d m = s / w;
        Eigen::Matrix3d c = ss / w - m * m.transpose();
        return 0.5 * (c + c.transpose());
    }
};

// Weight of eq. 5 for squared normalised distance q2 = (d / r)^2: 1 - (d/r)^3 inside, 0 at
// and beyond r.
inline double covariance_weight(double q2) {
    if (!(q2 < 1.0)) return 0.0;
    return 1.0 - q2 * std::sqrt(q2);
}

} // namespace fluidray::detail
