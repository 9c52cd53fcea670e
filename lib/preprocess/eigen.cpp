// Symmetric 3x3 eigen-decomposition with sorted eigenvalues and a rotation of eigenvectors,
// on Eigen's iterative (QR) or closed-form solver; see eigen.hpp.
#include "preprocess/eigen.hpp"
#include <Eigen/Eigenvalues>
#include <cmath>

namespace fluidray::detail {

namespace {

bool finite(const Eigen::Matrix3d& m) {
    return m.allFinite();
}

// Eigen returns ascending eigenvalues; we want descending, a proper rotation and no
// negative round-off.
void sort_descending(const Eigen::Vector3d& vals, const Eigen::Matrix3d& vecs,
                     Eigen::Vector3d& sigma, Eigen::Matrix3d& R) {
    for (int k = 0; k < 3; ++k) {
        sigma(k) = std::max(vals(2 - k), 0.0);
        R.col(k) = vecs.col(2 - k);
    }
    if (R.determinant() < 0.0) R.col(2) = -R.col(2);
}

// Gram–Schmidt on the closed-form eigenvectors: near-coincident eigenvalues leave them
// slightly non-orthogonal; any orthonormal basis of a (near-)degenerate eigenspace is an
// equally good answer.
void orthonormalise(Eigen::Matrix3d& R) {
    Eigen::Vector3d a = R.col(0);
    const double na = a.norm();
    if (!(na > 0.0))
        a = Eigen::Vector3d::UnitX();
    else
        a /= na;
    Eigen::Vector3d b = R.col(1) - a.dot(R.col(1)) * a;
    double nb = b.norm();
    if (!(nb > 1e-8)) {
        // Pick any direction orthogonal to a.
        b = std::abs(a.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
        b -= a.dot(b) * a;
        nb = b.norm();
    }
    b /= nb;
    R.col(0) = a;
    R.col(1) = b;
    R.col(2) = a.cross(b);
}

bool iterative(const Eigen::Matrix3d& C, Eigen::Vector3d& sigma, Eigen::Matrix3d& R) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
    es.compute(C, Eigen::ComputeEigenvectors);
    if (es.info() != Eigen::Success) return false;
    sort_descending(es.eigenvalues(), es.eigenvectors(), sigma, R);
    return sigma.allFinite() && finite(R);
}

bool direct(const Eigen::Matrix3d& C, Eigen::Vector3d& sigma, Eigen::Matrix3d& R) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
    es.computeDirect(C, Eigen::ComputeEigenvectors);
    if (es.info() != Eigen::Success) return false;
    sort_descending(es.eigenvalues(), es.eigenvectors(), sigma, R);
    if (!sigma.allFinite() || !finite(R)) return false;
    orthonormalise(R);
    return finite(R);
}

} // namespace

bool symmetric_eigen(const Eigen::Matrix3d& C, EigenSolver solver, Eigen::Vector3d& sigma,
                     Eigen::Matrix3d& R) {
    if (finite(C)) {
        if (solver == EigenSolver::Direct && direct(C, sigma, R)) return true;
        if (iterative(C, sigma, R)) return true;
    }
    sigma.setZero();
    R.setIdentity();
    return false;
}

} // namespace fluidray::detail
