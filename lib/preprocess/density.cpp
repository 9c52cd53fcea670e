// Densities and the thick part of the SurfaceModel (paper §4.2 "Compute ellipsoid bounding
// boxes" eq. 11 and "Compute weighted contributions per particle" eq. 2).
#include "fluidray/error.hpp"
#include "preprocess/grid.hpp"
#include "preprocess/workspace.hpp"
#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <string>

namespace fluidray::detail {

namespace {

// Outward rounding to float so that the float box still contains the double ellipsoid.
float round_down(double x) {
    float f = static_cast<float>(x);
    if (static_cast<double>(f) > x) f = std::nextafter(f, -std::numeric_limits<float>::infinity());
    return f;
}
float round_up(double x) {
    float f = static_cast<float>(x);
    if (static_cast<double>(f) < x) f = std::nextafter(f, std::numeric_limits<float>::infinity());
    return f;
}

// Largest semi-axis of {r : ||G r|| <= 1} = 1 / smallest eigenvalue of the symmetric G.
double largest_semi_axis(const Eigen::Matrix3d& G) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
    es.computeDirect(G, Eigen::EigenvaluesOnly);
    const double lmin = es.eigenvalues()(0);
    // The closed form is accurate to ~1e-12 relative here (G's condition is at most k_r);
    // the 1e-6 margin only makes sure no kernel is missed.
    if (lmin > 0.0 && std::isfinite(lmin)) return (1.0 + 1e-6) / lmin;
    // Fallback: the Frobenius norm of G^-1 bounds its spectral norm from above.
    return G.inverse().norm();
}

} // namespace

AABB ellipsoid_bounds(const Eigen::Vector3d& c, const Eigen::Matrix3d& G) {
    // x = c + G^-1 u with |u| <= 1: along axis k the extreme is the norm of row k of G^-1.
    const Eigen::Matrix3d Gi = G.inverse();
    AABB b;
    for (int k = 0; k < 3; ++k) {
        const double e = Gi.row(k).norm();
        b.lo(k) = round_down(c(k) - e);
        b.hi(k) = round_up(c(k) + e);
    }
    return b;
}

void compute_density_and_model(Workspace& ws, const PreprocessConfig& config, SurfaceModel& model) {
    const std::size_t n = ws.n_thick;
    if (ws.G.size() != n)
        throw Error(Stage::Density, "workspace G has " + std::to_string(ws.G.size()) +
                                        " kernels for " + std::to_string(n) + " thick particles");
    if (ws.xs.size() < n)
        throw Error(Stage::Density, "workspace xs is shorter than n_thick");

    // Determinants and the largest semi-axis of the frame: the radius of the gather query.
    std::vector<double> det(n);
    double radius = 0.0;
#pragma omp parallel for schedule(dynamic, 1024) reduction(max : radius)
    for (int64_t ii = 0; ii < static_cast<int64_t>(n); ++ii) {
        const std::size_t i = static_cast<std::size_t>(ii);
        det[i] = ws.G[i].determinant();
        radius = std::max(radius, largest_semi_axis(ws.G[i]));
    }
    for (std::size_t i = 0; i < n; ++i)
        if (!(det[i] > 0.0) || !std::isfinite(det[i]) || !ws.G[i].allFinite())
            throw Error(Stage::Density, "G[" + std::to_string(i) + "] is not positive definite");

    // rho_i (eq. 2) = sum over thick j whose ellipsoid contains x̄_i of det(G_j) P(||G_j r||),
    // i included: a gather over a thick-only grid with the largest semi-axis as radius, then
    // the exact ellipsoid test.
    ws.rho.assign(n, 0.0);
    if (n > 0) {
        const std::vector<Eigen::Vector3d>& pts = ws.xs;
        // Cells of half the query radius: ~16 R^3 of candidates per query instead of 27 R^3.
        const HashGrid grid(pts, 0.5 * radius, n);
#pragma omp parallel for schedule(dynamic, 256)
        for (int64_t ii = 0; ii < static_cast<int64_t>(n); ++ii) {
            const std::size_t i = static_cast<std::size_t>(ii);
            const Eigen::Vector3d xi = pts[i];
            double rho = 0.0;
            grid.for_each_within(xi, radius, [&](uint32_t j, double) {
                const double q2 = (ws.G[j] * (xi - pts[j])).squaredNorm();
                if (q2 < 1.0) rho += det[j] * kernel_profile(std::sqrt(q2));
            });
            ws.rho[i] = rho;
        }
    }

    // The thick part of the model, owned particles only, in regrouped order.
    std::vector<uint32_t> slot(n);
    std::size_t owned = 0;
    for (std::size_t i = 0; i < n; ++i) {
        slot[i] = static_cast<uint32_t>(owned);
        if (!(i < ws.ghost.size() && ws.ghost[i])) ++owned;
    }
    model.origin = ws.origin;
    model.h_avg = static_cast<float>(ws.h_avg);
    model.iso = static_cast<float>(config.iso);
    model.centre.resize(owned);
    model.G.resize(owned);
    model.bounds.resize(owned);
    model.coeff.resize(owned);
    model.source_index.resize(owned);
#pragma omp parallel for schedule(dynamic, 1024)
    for (int64_t ii = 0; ii < static_cast<int64_t>(n); ++ii) {
        const std::size_t i = static_cast<std::size_t>(ii);
        if (i < ws.ghost.size() && ws.ghost[i]) continue;
        const std::size_t o = slot[i];
        model.centre[o] = ws.xs[i].cast<float>();
        model.G[o] = ws.G[i].cast<float>();
        // Bounds of the kernel the renderer sees: float centre and float G.
        model.bounds[o] = ellipsoid_bounds(model.centre[o].cast<double>(), model.G[o].cast<double>());
        // rho_i >= det(G_i) P(0) = det(G_i) > 0, so the coefficient is in (0, 1].
        model.coeff[o] = static_cast<float>(det[i] / ws.rho[i]);
        model.source_index[o] = i < ws.source.size() ? ws.source[i] : static_cast<uint32_t>(i);
    }
}

} // namespace fluidray::detail
