// test_render_models.hpp — hand-built SurfaceModels for the renderer tests (isolated kernels,
// ellipsoids, lattice blocks, random clusters) with densities and fields from oracles.hpp.
#pragma once
#include "fluidray/model.hpp"
#include "fluidray/render.hpp"
#include "oracles.hpp"
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace fluidray_test {

using Eigen::Matrix3f;
using Eigen::Vector3d;
using Eigen::Vector3f;
using fluidray::SurfaceModel;

// q* with P(q*) = level (P decreasing on [0, 1]), from the test's own P.
inline double profile_root(double level) {
    return fluidray::oracle::iso_root(level);
}

inline void add_kernel(SurfaceModel& m, const Vector3f& c, const Matrix3f& G, float coeff,
                       float attribute = 0.0f) {
    m.centre.push_back(c);
    m.G.push_back(G);
    m.coeff.push_back(coeff);
    m.source_index.push_back(static_cast<uint32_t>(m.centre.size() - 1));
    if (!m.attribute.empty() || attribute != 0.0f) {
        m.attribute.resize(m.centre.size() - 1, 0.0f);
        m.attribute.push_back(attribute);
    }
}

// Tight bounds of every kernel (paper eq. 11): half extent k = norm of row k of G^-1.
inline void compute_bounds(SurfaceModel& m) {
    m.bounds.resize(m.thick_count());
    for (std::size_t i = 0; i < m.thick_count(); ++i) {
        const Eigen::Matrix3d Gi = m.G[i].cast<double>().inverse();
        for (int k = 0; k < 3; ++k) {
            const double e = Gi.row(k).norm() * (1.0 + 1e-6);
            m.bounds[i].lo[k] = static_cast<float>(m.centre[i][k] - e);
            m.bounds[i].hi[k] = static_cast<float>(m.centre[i][k] + e);
        }
    }
}

// coeff_i = det(G_i) / rho_i with rho_i = sum_j det(G_j) P(|G_j (x_i - x_j)|) over all kernels
// (the test's O(n^2) sum of paper eq. 2), then the bounds.
inline void brute_force_coefficients(SurfaceModel& m) {
    const std::size_t n = m.thick_count();
    const std::vector<double> rho = fluidray::oracle::densities(m.centre, m.G, n);
    m.coeff.assign(n, 0.0f);
    for (std::size_t i = 0; i < n; ++i)
        m.coeff[i] = static_cast<float>(m.G[i].cast<double>().determinant() / rho[i]);
    compute_bounds(m);
}

// The field of the model at x by the test's own sum (eq. 1).
inline double field(const SurfaceModel& m, const Vector3d& x) {
    return fluidray::oracle::field(m.centre, m.G, m.coeff, m.thick_count(), x);
}

// A block of nx x ny x nz lattice particles (spacing 0.4 h, the paper's ideal spacing) with
// isotropic kernels G = I / (support h): particles within 0.8 h of a face are thick kernels,
// the rest inner spheres of radius 0.5 h. Lower corner at `lo`.
inline void add_lattice_block(SurfaceModel& m, const Vector3f& lo, int nx, int ny, int nz, float h,
                              float support = 1.0f) {
    const float s = 0.4f * h;
    const Matrix3f G = Matrix3f::Identity() / (support * h);
    for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                const Vector3f p = lo + s * Vector3f(float(i), float(j), float(k));
                const float d = s * float(std::min({i, j, k, nx - 1 - i, ny - 1 - j, nz - 1 - k}));
                if (d < 0.8f * h) {
                    add_kernel(m, p, G, 1.0f, p.y());
                } else {
                    m.inner_centre.push_back(p);
                    m.inner_radius.push_back(0.5f * h);
                }
            }
}

// A vector of seeded draws of `dist`, one draw per statement, the last component first. The
// arguments of one call are unsequenced: GCC evaluates Vector3f(u(rng), u(rng), u(rng)) right
// to left and clang left to right, so such a vector, and every scene built from it, is another
// one in a clang build (issue 19: golden images 7.6/255 and up to 4.9 h off, the analytic
// ellipsoid turned so that it covered 441 pixels instead of 562). Last first is GCC's order,
// the one the golden files and the values measured in these tests were made with.
template <class Vec, class Dist, class Rng>
Vec draws(Dist& dist, Rng& rng) {
    Vec v;
    for (Eigen::Index k = v.size() - 1; k >= 0; --k)
        v[k] = static_cast<typename Vec::Scalar>(dist(rng));
    return v;
}

// Random rotation from a seeded generator.
inline Matrix3f random_rotation(std::mt19937& rng) {
    std::normal_distribution<float> nd(0.0f, 1.0f);
    const Eigen::Vector4f wxyz = draws<Eigen::Vector4f>(nd, rng);
    Eigen::Quaternionf q(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);
    q.normalize();
    return q.toRotationMatrix();
}

// `clusters` clusters of `per_cluster` random ellipsoids (axes 0.6..1.4 h) spread over
// ~1.2 h around random centres in a box of size `extent` h; brute-force coefficients; inner
// spheres (radius 0.25 h) only where the field stays above iso * 1.5 on the whole sphere,
// so they lie strictly inside the surface as the method assumes.
inline SurfaceModel random_clusters(uint32_t seed, int clusters, int per_cluster, float h,
                                    float extent = 6.0f) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::normal_distribution<float> nd(0.0f, 1.0f);
    SurfaceModel m;
    m.h_avg = h;
    for (int c = 0; c < clusters; ++c) {
        const Vector3f cc = extent * h * draws<Vector3f>(u, rng);
        for (int i = 0; i < per_cluster; ++i) {
            const Vector3f p = cc + 0.6f * h * draws<Vector3f>(nd, rng);
            const Matrix3f R = random_rotation(rng);
            const Vector3f ax = Vector3f::Constant(0.6f) + 0.8f * draws<Vector3f>(u, rng);
            const Matrix3f G = R * ax.cwiseInverse().asDiagonal() * R.transpose() / h;
            add_kernel(m, p, G, 1.0f, u(rng));
        }
    }
    brute_force_coefficients(m);
    // Inner spheres at kernel centres that are deep inside.
    const float r = 0.25f * h;
    const int dirs = 26;
    for (std::size_t i = 0; i < m.thick_count(); i += 2) {
        bool deep = field(m, m.centre[i].cast<double>()) > 1.5 * m.iso;
        for (int d = 0; d < dirs && deep; ++d) {
            const int a = d < 13 ? d : d + 1; // skip the centre of the 3x3x3 stencil
            const Vector3f dir =
                Vector3f(float(a % 3) - 1, float((a / 3) % 3) - 1, float(a / 9) - 1).normalized();
            deep = field(m, (m.centre[i] + r * dir).cast<double>()) >
                   1.5 * m.iso;
        }
        if (deep) {
            m.inner_centre.push_back(m.centre[i]);
            m.inner_radius.push_back(r);
        }
    }
    return m;
}

// Depth difference of two images in units of h, computed here rather than by compare_depth()
// (whose own test checks it against this): over the pixels both hit, the median and the 99th
// percentile by nearest rank (sorted error at index round(q (n - 1))) and the maximum; the
// fraction of pixels exactly one image hits.
inline fluidray::DepthError depth_error(const fluidray::Image& a, const fluidray::Image& b,
                                        double h) {
    fluidray::DepthError e;
    std::vector<double> err;
    std::size_t one = 0;
    for (std::size_t i = 0; i < a.depth.size(); ++i) {
        const bool ha = std::isfinite(a.depth[i]), hb = std::isfinite(b.depth[i]);
        if (ha && hb)
            err.push_back(std::abs(double(a.depth[i]) - double(b.depth[i])) / h);
        else if (ha != hb)
            ++one;
    }
    e.both_hit = err.size();
    e.mismatch_fraction = a.depth.empty() ? 0.0 : double(one) / double(a.depth.size());
    if (err.empty()) return e;
    std::sort(err.begin(), err.end());
    const auto rank = [&](double q) {
        return err[static_cast<std::size_t>(std::lround(q * double(err.size() - 1)))];
    };
    e.median = rank(0.5);
    e.p99 = rank(0.99);
    e.max = err.back();
    return e;
}

// A camera looking at the model's bounds from an oblique direction.
inline fluidray::Camera frame_model(const SurfaceModel& m, double aspect, double fov = 40.0) {
    const fluidray::AABB b = m.bounds_all();
    const Vector3d lo = m.origin + b.lo.cast<double>(), hi = m.origin + b.hi.cast<double>();
    return fluidray::Camera::frame(lo, hi, aspect, fov);
}

} // namespace fluidray_test
