// Anisotropic kernels of the thick boundary (paper §4.2 "Compute anisotropic kernels",
// eq. 6–10): weighted PCA of the smoothed neighbourhood, clamped, scaled by ks(h).
#include "fluidray/error.hpp"
#include "preprocess/eigen.hpp"
#include "preprocess/sqrt.hpp"
#include "preprocess/workspace.hpp"
#include <Eigen/Dense>
#include <atomic>
#include <cmath>
#include <string>

namespace fluidray::detail {

namespace {

// sigma_1 below this (units of h^2, i.e. a spread below ~1e-6 h) means all neighbours
// coincide with the particle: no direction can be trusted.
constexpr double degenerate_sigma = 1e-12;

bool positive_definite_finite(const Eigen::Matrix3d& G) {
    if (!G.allFinite()) return false;
    // Leading principal minors (Sylvester) of the symmetric G.
    const double m1 = G(0, 0);
    const double m2 = G(0, 0) * G(1, 1) - G(0, 1) * G(1, 0);
    const double m3 = G.determinant();
    return m1 > 0.0 && m2 > 0.0 && m3 > 0.0 && std::isfinite(m3);
}

void check_config(const PreprocessConfig& c) {
    if (!(c.k_r >= 1.0) || !std::isfinite(c.k_r))
        throw Error(Stage::Kernels, "config.k_r must be >= 1, got " + std::to_string(c.k_r));
    if (!(c.k_n > 0.0) || !std::isfinite(c.k_n))
        throw Error(Stage::Kernels, "config.k_n must be > 0, got " + std::to_string(c.k_n));
    if (!(c.v_max > 0.0) || !std::isfinite(c.v_max))
        throw Error(Stage::Kernels, "config.v_max must be > 0, got " + std::to_string(c.v_max));
    if (!(c.stretch >= 0.0) || !std::isfinite(c.stretch))
        throw Error(Stage::Kernels,
                    "config.stretch must be >= 0, got " + std::to_string(c.stretch));
}

} // namespace

double lattice_scaling() {
    // Computed once: the neighbourhood is the same for every h because C is in units of h.
    static const double value = [] {
        WeightedCovariance acc;
        const int n = static_cast<int>(std::ceil(kernel_radius / 0.4));
        for (int a = -n; a <= n; ++a)
            for (int b = -n; b <= n; ++b)
                for (int c = -n; c <= n; ++c) {
                    const Eigen::Vector3d u(0.4 * a, 0.4 * b, 0.4 * c);
                    const double q2 = u.squaredNorm() / (kernel_radius * kernel_radius);
                    if (q2 > 1.0) continue;
                    acc.add(u, covariance_weight(q2));
                }
        return std::pow(acc.covariance().determinant(), -1.0 / 3.0);
    }();
    return value;
}

Eigen::Matrix3d isolated_kernel(const Eigen::Vector3d& v, double h,
                                const PreprocessConfig& config) {
    // Direction and speed without overflow for huge components; non-finite v is no velocity.
    double speed = 0.0;
    Eigen::Vector3d dir = Eigen::Vector3d::UnitX();
    if (v.allFinite()) {
        const double vmax = v.cwiseAbs().maxCoeff();
        if (vmax > 0.0) {
            const Eigen::Vector3d s = v / vmax;
            const double n = s.norm();
            dir = s / n;
            speed = vmax * n; // may be +inf: min() with v_max below copes
        }
    }
    const double vn = std::min(speed / h, config.v_max);
    const double m_a =
        1.0 + config.stretch * (std::isfinite(vn) ? vn : config.v_max) / config.v_max;
    const double inv_m_b = std::sqrt(m_a); // m_b = 1/sqrt(m_a) keeps the volume
    // G = (1/h) R S^-1 R^T with R e_x = dir and S = k_n diag(m_a, m_b, m_b): only the first
    // column of R matters because the other two axes are equal.
    const Eigen::Matrix3d P = dir * dir.transpose();
    const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
    return (P / m_a + (I - P) * inv_m_b) / (h * config.k_n);
}

void compute_kernels(Workspace& ws, const ScalingCurve& ks, const PreprocessConfig& config) {
    check_config(config);
    const std::size_t n = ws.n_thick;
    const std::size_t total = ws.size();
    if (ws.xs.size() != total || ws.h.size() != total || ws.kind.size() < n ||
        ws.component.size() < n)
        throw Error(Stage::Kernels, "workspace arrays xs/h/kind/component do not match x (" +
                                        std::to_string(total) + " particles)");
    if (n > total) throw Error(Stage::Kernels, "workspace n_thick exceeds the particle count");
    if (ws.nb_offset.size() != n + 1 || (n > 0 && ws.nb_offset[n] != ws.nb_index.size()))
        throw Error(Stage::Kernels, "workspace nb_offset must have n_thick + 1 entries ending at "
                                    "nb_index.size()");
    for (std::size_t i = 0; i < n; ++i) {
        if (!(ws.h[i] > 0.0) || !std::isfinite(ws.h[i]))
            throw Error(Stage::Kernels, "h[" + std::to_string(i) +
                                            "] = " + std::to_string(ws.h[i]) +
                                            " is not positive and finite");
        if (!ws.isolated(i)) {
            const double k = ks(ws.h[i]);
            if (!(k > 0.0) || !std::isfinite(k))
                throw Error(Stage::Kernels,
                            "ks(h) = " + std::to_string(k) + " at h[" + std::to_string(i) +
                                "] = " + std::to_string(ws.h[i]) + " is not positive and finite");
        }
    }

    ws.G.assign(n, Eigen::Matrix3d::Identity());
    ws.degenerate.assign(n, 0);
    std::atomic<int64_t> bad_index{-1};
    const bool have_v = ws.v.size() == total;
    const double kr = config.k_r;
    const double r2 = kernel_radius * kernel_radius;
    const auto comp_of = [&](std::size_t j) -> int32_t {
        return j < ws.component.size() ? ws.component[j] : -1;
    };

#pragma omp parallel
    {
        // The neighbours that count, collected first and summed after in a loop of their own.
        std::vector<std::pair<Eigen::Vector3d, double>> terms;
        terms.reserve(256);
#pragma omp for schedule(dynamic, 256)
        for (int64_t ii = 0; ii < static_cast<int64_t>(n); ++ii) {
            const std::size_t i = static_cast<std::size_t>(ii);
            const double h = ws.h[i];
            const Eigen::Vector3d vi = have_v ? ws.v[i] : Eigen::Vector3d::Zero();
            if (ws.isolated(i)) {
                ws.G[i] = isolated_kernel(vi, h, config);
                continue;
            }
            // Weighted mean and covariance (eq. 6–7) over the cached neighbours within h_i of the
            // smoothed position, same component or inner, with i itself (w_ii = 1) as in the
            // smoothing; offsets relative to x̄_i and in units of h_i.
            const Eigen::Vector3d xi = ws.xs[i];
            const double inv_h = 1.0 / h;
            const int32_t ci = ws.component[i];
            const uint32_t k0 = ws.nb_offset[i], k1 = ws.nb_offset[i + 1];
            terms.resize(k1 - k0);
            std::size_t used = 0;
            for (uint32_t k = k0; k < k1; ++k) {
                const uint32_t j = ws.nb_index[k];
                if (j >= total) {
                    bad_index.store(static_cast<int64_t>(k));
                    continue;
                }
                const int32_t cj = comp_of(j);
                const Eigen::Vector3d u = (ws.xs[j] - xi) * inv_h;
                const double q2 = u.squaredNorm() / r2;
                // Kept without a branch: about half the cached neighbours (within 1.25 h_i of x_i)
                // lie beyond h_i of x̄_i, unpredictably. The weight is covariance_weight(q2).
                terms[used] = {u, 1.0 - q2 * sqrt_nonneg(q2)};
                used += j != i && (cj == ci || cj == -1) && q2 < 1.0;
            }
            WeightedCovariance acc;
            acc.add(Eigen::Vector3d::Zero(), 1.0);
            for (std::size_t t = 0; t < used; ++t)
                acc.add(terms[t].first, terms[t].second);

            // Principal axes (eq. 8), clamped to the ratio k_r, scaled by ks(h_i) (eq. 9).
            bool ok = used > 0;
            Eigen::Vector3d sigma;
            Eigen::Matrix3d R;
            if (ok) ok = symmetric_eigen(acc.covariance(), config.eigen_solver, sigma, R);
            if (ok) ok = sigma(0) > degenerate_sigma;
            if (ok) {
                const double floor = sigma(0) / kr;
                const double s = ks(h);
                const Eigen::Vector3d inv(1.0 / (s * sigma(0)),
                                          1.0 / (s * std::max(sigma(1), floor)),
                                          1.0 / (s * std::max(sigma(2), floor)));
                Eigen::Matrix3d G = (R * inv.asDiagonal() * R.transpose()) * inv_h;
                G = 0.5 * (G + G.transpose());
                ok = positive_definite_finite(G);
                if (ok) ws.G[i] = G;
            }
            if (!ok) {
                ws.G[i] = isolated_kernel(vi, h, config);
                ws.degenerate[i] = 1;
            }
        }
    }

    if (bad_index.load() >= 0)
        throw Error(Stage::Kernels, "nb_index[" + std::to_string(bad_index.load()) +
                                        "] is out of range (" + std::to_string(total) +
                                        " particles)");
}

} // namespace fluidray::detail
