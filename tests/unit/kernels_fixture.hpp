// Hand-made preprocessing workspaces for the kernel, scaling and density tests: every
// particle thick, one component, no smoothing, neighbours by brute force.
#pragma once
#include "fluidray/preprocess.hpp"
#include "oracles.hpp"
#include "preprocess/workspace.hpp"
#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <vector>

namespace fluidray::test {

// All particles thick (kind free surface, or isolated when N_i < 20), component 0, xs = x,
// nb = the other particles within r_smooth * h_i, sorted.
inline detail::Workspace make_workspace(const std::vector<Eigen::Vector3d>& pts,
                                        const std::vector<double>& h,
                                        const PreprocessConfig& config = {},
                                        const std::vector<Eigen::Vector3d>& v = {}) {
    detail::Workspace ws;
    const std::size_t n = pts.size();
    ws.x = pts;
    ws.xs = pts;
    ws.h = h;
    ws.v = v.empty() ? std::vector<Eigen::Vector3d>(n, Eigen::Vector3d::Zero()) : v;
    double s = 0.0;
    for (double x : h)
        s += x;
    ws.h_avg = n ? s / n : 0.0;
    ws.kind.assign(n, static_cast<int32_t>(Kind::FreeSurface));
    ws.neighbours_h.assign(n, 0);
    ws.ghost.assign(n, 0);
    ws.source.resize(n);
    ws.component.assign(n, 0);
    ws.n_thick = n;
    ws.nb_offset.assign(1, 0);
    for (std::size_t i = 0; i < n; ++i) {
        ws.source[i] = static_cast<uint32_t>(i);
        const double rs = config.r_smooth * h[i];
        for (std::size_t j = 0; j < n; ++j) {
            if (j == i) continue;
            const double d2 = (pts[j] - pts[i]).squaredNorm();
            if (d2 <= rs * rs) ws.nb_index.push_back(static_cast<uint32_t>(j));
            if (d2 <= h[i] * h[i]) ++ws.neighbours_h[i];
        }
        ws.nb_offset.push_back(static_cast<uint32_t>(ws.nb_index.size()));
        if (ws.neighbours_h[i] < static_cast<uint32_t>(config.isolated_neighbours))
            ws.kind[i] = static_cast<int32_t>(Kind::Isolated);
    }
    return ws;
}

// A block of nx * ny * nz simple-cubic lattice points at the given spacing, from `lo`.
inline std::vector<Eigen::Vector3d>
lattice_block(int nx, int ny, int nz, double spacing,
              const Eigen::Vector3d& lo = Eigen::Vector3d::Zero()) {
    std::vector<Eigen::Vector3d> p;
    for (int z = 0; z < nz; ++z)
        for (int y = 0; y < ny; ++y)
            for (int x = 0; x < nx; ++x)
                p.push_back(lo + spacing * Eigen::Vector3d(x, y, z));
    return p;
}

// The field of a model at x by the test's own sum (oracles.hpp), not field_brute_force().
inline double model_field(const SurfaceModel& m, const Eigen::Vector3d& x) {
    return oracle::field(m.centre, m.G, m.coeff, m.thick_count(), x);
}

// k_s of a full lattice neighbourhood from the closed form in oracles.hpp.
inline double lattice_ks() {
    return oracle::lattice_ks_closed_form();
}

inline detail::ScalingCurve constant_scaling(double ks, double h_avg = 1.0) {
    detail::ScalingCurve c;
    c.fit = ScalingFit::Constant;
    c.coeffs = {ks};
    c.h_avg = h_avg;
    return c;
}

// Semi-axes of {r : ||G r|| <= 1}, descending, and their directions (columns).
inline Eigen::Vector3d semi_axes(const Eigen::Matrix3d& G, Eigen::Matrix3d* dirs = nullptr) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(G);
    const Eigen::Vector3d l = es.eigenvalues(); // ascending -> semi-axes descending
    if (dirs) *dirs = es.eigenvectors();
    return l.cwiseInverse();
}

inline bool positive_definite(const Eigen::Matrix3d& G) {
    if (!G.allFinite()) return false;
    if ((G - G.transpose()).norm() > 1e-9 * G.norm()) return false;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(G);
    return es.eigenvalues().minCoeff() > 0.0;
}

} // namespace fluidray::test
