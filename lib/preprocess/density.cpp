// Densities and the thick part of the SurfaceModel (paper §4.2 "Compute ellipsoid bounding
// boxes" eq. 11 and "Compute weighted contributions per particle" eq. 2).
#include "fluidray/error.hpp"
#include "preprocess/workspace.hpp"
#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#if defined(__SSE2__) && !defined(FLUIDRAY_NO_SIMD)
#include <emmintrin.h>
#endif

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

// The thick kernels sorted by cell (z, y, x) into one contiguous array, so that a gather
// reads neighbouring kernels from consecutive memory. A dense table of (z, y) rows gives
// each row's range; within a row a short binary search finds the first cell of the query.
// Cells are the query radius: finer cells cut candidates but cost more rows, and on the real
// SPlisHSPlasH frame cells of R beat R/2 and R/3 (measured); coarser when the row table
// would outgrow a few entries per kernel (sparse frames).
class CellSorted {
  public:
    // Over the kernels `members` (non-empty, ascending), whose semi-axes are all <= radius;
    // queries and members have no coordinate beyond max_abs in magnitude.
    CellSorted(const Workspace& ws, const std::vector<double>& det, const std::vector<double>& semi,
               const std::vector<uint32_t>& members, double radius, double max_abs)
        : radius_(radius), max_abs_(max_abs) {
        const std::size_t n = members.size();
        Eigen::Vector3d lo = ws.xs[members[0]], hi = lo;
        for (uint32_t i : members) {
            lo = lo.cwiseMin(ws.xs[i]);
            hi = hi.cwiseMax(ws.xs[i]);
        }
        // Padded by one query radius. Queries from farther away are clamped to the border
        // cells, which is still exact: a member within r of the query lies in a cell between
        // the clamped ends.
        lo_ = lo - Eigen::Vector3d::Constant(radius);
        const Eigen::Vector3d extent = (hi - lo) + Eigen::Vector3d::Constant(2.0 * radius);
        cell_ = radius;
        const double max_rows = 4.0 * static_cast<double>(n) + 1024.0;
        for (;;) {
            for (int k = 0; k < 3; ++k)
                dim_[k] = static_cast<int64_t>(std::floor(extent(k) / cell_)) + 1;
            if (double(dim_[1]) * double(dim_[2]) <= max_rows && double(dim_[0]) * max_rows < 9e18)
                break;
            cell_ *= 1.5;
        }
        inv_ = 1.0 / cell_;
        // Sorted by (cell key, index): a counting sort into rows (members are ascending, so
        // each row is too), then each row by key, in parallel. Same order as one global sort.
        std::vector<uint64_t> key(n);
#pragma omp parallel for schedule(static)
        for (int64_t i = 0; i < static_cast<int64_t>(n); ++i)
            key[i] = key_of(ws.xs[members[i]]);
        row_start_.assign(static_cast<std::size_t>(dim_[1] * dim_[2]) + 1, 0);
        for (std::size_t k = 0; k < n; ++k)
            ++row_start_[key[k] / dim_[0] + 1];
        for (std::size_t r = 1; r < row_start_.size(); ++r)
            row_start_[r] += row_start_[r - 1];
        std::vector<std::pair<uint64_t, uint32_t>> order(n);
        {
            std::vector<uint32_t> fill(row_start_.begin(), row_start_.end() - 1);
            for (std::size_t k = 0; k < n; ++k)
                order[fill[key[k] / dim_[0]]++] = {key[k], members[k]};
        }
        const auto rows = static_cast<int64_t>(row_start_.size() - 1);
#pragma omp parallel for schedule(dynamic, 64)
        for (int64_t r = 0; r < rows; ++r)
            if (row_start_[r + 1] - row_start_[r] > 1)
                std::sort(order.begin() + row_start_[r], order.begin() + row_start_[r + 1]);
        keys_.resize(n);
        near_.resize(n);
        far_.resize(n);
        fx_.resize(n);
        fy_.resize(n);
        fz_.resize(n);
        fa2_.resize(n);
#pragma omp parallel for schedule(static)
        for (int64_t kk = 0; kk < static_cast<int64_t>(n); ++kk) {
            const std::size_t k = static_cast<std::size_t>(kk);
            const uint32_t j = order[k].second;
            keys_[k] = order[k].first;
            near_[k] = {ws.xs[j], semi[j] * semi[j]};
            far_[k] = {ws.G[j], det[j]};
            fx_[k] = static_cast<float>(ws.xs[j].x());
            fy_[k] = static_cast<float>(ws.xs[j].y());
            fz_[k] = static_cast<float>(ws.xs[j].z());
            // The float prefilter passes whatever the double test d <= a_j passes: a_j widened
            // by the float rounding of the coordinates (relative 2^-24 of max_abs each) and of
            // the distance sum.
            const double a = semi[j] + 1e-6 * (max_abs + semi[j]);
            fa2_[k] = static_cast<float>(a * a * (1.0 + 1e-5));
        }
        // Where the box holds at most 8 cells per member: the first member of every cell, so
        // that a row's x-range is two loads instead of two binary searches (which took most
        // of the gather: a row holds thousands of members).
        const double cells = double(dim_[0]) * double(rows);
        if (cells <= 8.0 * static_cast<double>(n) + 4096.0) {
            cell_start_.assign(static_cast<std::size_t>(cells) + 1, static_cast<uint32_t>(n));
#pragma omp parallel for schedule(dynamic, 64)
            for (int64_t r = 0; r < rows; ++r) {
                uint32_t k = row_start_[r];
                const uint64_t c0 = static_cast<uint64_t>(r) * static_cast<uint64_t>(dim_[0]);
                for (uint64_t c = c0; c < c0 + static_cast<uint64_t>(dim_[0]); ++c) {
                    while (k < row_start_[r + 1] && keys_[k] < c)
                        ++k;
                    cell_start_[c] = k;
                }
            }
        }
    }

    // Sum of det(G_j) P(||G_j (q - x_j)||) over the members whose support contains q.
    double density(const Eigen::Vector3d& q) const {
        const double r = radius_;
        const int64_t y0 = coord(q.y() - r, 1), y1 = coord(q.y() + r, 1);
        const int64_t z0 = coord(q.z() - r, 2), z1 = coord(q.z() + r, 2);
        const double r2 = r * r;
        // Beyond max_abs the prefilter's rounding bound does not hold: every candidate passes.
        const bool prefilter = q.cwiseAbs().maxCoeff() <= max_abs_;
        double rho = 0.0;
        for (int64_t z = z0; z <= z1; ++z) {
            const double dz = gap(q.z(), z, 2);
            for (int64_t y = y0; y <= y1; ++y) {
                // Only the x-range of the ball's slice through this row of cells.
                const double dy = gap(q.y(), y, 1);
                const double rest = r2 - dy * dy - dz * dz;
                if (rest < 0.0) continue;
                const uint64_t row = static_cast<uint64_t>(z * dim_[1] + y);
                const uint32_t b = row_start_[row], e = row_start_[row + 1];
                if (b == e) continue;
                const double half = std::sqrt(rest);
                const uint64_t kb = row * dim_[0] + coord(q.x() - half, 0);
                const uint64_t ke = row * dim_[0] + coord(q.x() + half, 0);
                uint32_t k0, k1;
                if (!cell_start_.empty()) {
                    k0 = cell_start_[kb];
                    k1 = cell_start_[ke + 1];
                } else {
                    const auto kb_it = std::lower_bound(keys_.begin() + b, keys_.begin() + e, kb);
                    const auto ke_it = std::upper_bound(kb_it, keys_.begin() + e, ke);
                    k0 = static_cast<uint32_t>(kb_it - keys_.begin());
                    k1 = static_cast<uint32_t>(ke_it - keys_.begin());
                }
                rho = prefilter ? scan<true>(k0, k1, q, rho) : scan<false>(k0, k1, q, rho);
            }
        }
        return rho;
    }

  private:
    // The semi-axis test reads only `near_` (32 bytes a kernel); G is read for the few
    // candidates that pass it.
    struct Near {
        Eigen::Vector3d p;
        double a2;
    };
    struct Far {
        Eigen::Matrix3d G;
        double det;
    };

    // Adds the contributions of members [k0, k1) to rho, in order: candidates that pass the
    // float semi-axis prefilter (four at a time) take the exact double test, then the
    // ellipsoid's. The prefilter only skips members the exact tests reject, so the sum is the
    // one without it, bit for bit.
    template <bool kPrefilter>
    double scan(uint32_t k0, uint32_t k1, const Eigen::Vector3d& q, double rho) const {
        auto exact = [&](uint32_t k) {
            const Near& c = near_[k];
            const Eigen::Vector3d d = q - c.p;
            if (d.squaredNorm() > c.a2) return;
            const Far& f = far_[k];
            const double q2 = (f.G * d).squaredNorm();
            if (q2 < 1.0) rho += f.det * kernel_profile(std::sqrt(q2));
        };
        if (!kPrefilter) {
            for (uint32_t k = k0; k < k1; ++k)
                exact(k);
            return rho;
        }
        // Blocks of candidates: the prefilter's survivors (about one in five, unpredictably)
        // are first written to a buffer without a branch, then tested in order.
        const float qx = static_cast<float>(q.x()), qy = static_cast<float>(q.y()),
                    qz = static_cast<float>(q.z());
        constexpr uint32_t kBlock = 128;
        uint32_t buf[kBlock];
        for (uint32_t b = k0; b < k1; b += kBlock) {
            const uint32_t e = std::min(k1, b + kBlock);
            uint32_t n = 0, k = b;
#if defined(__SSE2__) && !defined(FLUIDRAY_NO_SIMD)
            const __m128 vx = _mm_set1_ps(qx), vy = _mm_set1_ps(qy), vz = _mm_set1_ps(qz);
            for (; k + 4 <= e; k += 4) {
                const __m128 dx = _mm_sub_ps(_mm_loadu_ps(fx_.data() + k), vx);
                const __m128 dy = _mm_sub_ps(_mm_loadu_ps(fy_.data() + k), vy);
                const __m128 dz = _mm_sub_ps(_mm_loadu_ps(fz_.data() + k), vz);
                const __m128 d2 = _mm_add_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)),
                                             _mm_mul_ps(dz, dz));
                const auto mask = static_cast<unsigned>(
                    _mm_movemask_ps(_mm_cmple_ps(d2, _mm_loadu_ps(fa2_.data() + k))));
                for (uint32_t l = 0; l < 4; ++l) {
                    buf[n] = k + l;
                    n += (mask >> l) & 1u;
                }
            }
#endif
            for (; k < e; ++k) {
                const float dx = fx_[k] - qx, dy = fy_[k] - qy, dz = fz_[k] - qz;
                buf[n] = k;
                n += dx * dx + dy * dy + dz * dz <= fa2_[k];
            }
            for (uint32_t t = 0; t < n; ++t)
                exact(buf[t]);
        }
        return rho;
    }
    // Distance from v to the slab of cell c along an axis (0 inside it).
    double gap(double v, int64_t c, int axis) const {
        const double a = lo_(axis) + static_cast<double>(c) * cell_, b = a + cell_;
        return v < a ? a - v : (v > b ? v - b : 0.0);
    }
    int64_t coord(double v, int axis) const {
        const double c = std::floor((v - lo_(axis)) * inv_);
        return static_cast<int64_t>(std::min(std::max(c, 0.0), double(dim_[axis] - 1)));
    }
    uint64_t key_of(const Eigen::Vector3d& p) const {
        return static_cast<uint64_t>((coord(p.z(), 2) * dim_[1] + coord(p.y(), 1)) * dim_[0] +
                                     coord(p.x(), 0));
    }

    Eigen::Vector3d lo_;
    double radius_ = 0.0, cell_ = 1.0, inv_ = 1.0, max_abs_ = 0.0;
    int64_t dim_[3] = {1, 1, 1};
    std::vector<uint64_t> keys_;
    std::vector<uint32_t> row_start_;
    std::vector<uint32_t> cell_start_; // first member at or after each cell (dense boxes only)
    std::vector<Near> near_;
    std::vector<Far> far_;
    std::vector<float> fx_, fy_, fz_, fa2_; // positions and widened squared semi-axes (float)
};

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
    if (ws.xs.size() < n) throw Error(Stage::Density, "workspace xs is shorter than n_thick");

    // Determinants and semi-axes: the radii of the gather queries.
    std::vector<double> det(n), semi(n);
#pragma omp parallel for schedule(dynamic, 1024)
    for (int64_t ii = 0; ii < static_cast<int64_t>(n); ++ii) {
        const std::size_t i = static_cast<std::size_t>(ii);
        det[i] = ws.G[i].determinant();
        semi[i] = largest_semi_axis(ws.G[i]);
    }
    for (std::size_t i = 0; i < n; ++i)
        if (!(det[i] > 0.0) || !std::isfinite(det[i]) || !ws.G[i].allFinite())
            throw Error(Stage::Density, "G[" + std::to_string(i) + "] is not positive definite");

    // rho_i (eq. 2) = sum over thick j whose ellipsoid contains x̄_i of det(G_j) P(||G_j r||),
    // i included: gathers per level of semi-axis (below), a per-kernel
    // semi-axis test, then the exact ellipsoid test.
    ws.rho.assign(n, 0.0);
    if (n > 0) {
        // Levels of kernels by semi-axis, each queried with its own largest semi-axis, so that
        // a few long kernels of thin sheets (semi-axes up to ~2.5 h) or a wide spread of h do
        // not inflate the query of all the others. A level spans a factor 2 in semi-axis and
        // holds at least 2 % of the kernels (each level costs every query its rows); both
        // measured best of {1.5, 2, 3} x {0, 2 %, 5 %} on the real frame. Built from the
        // largest kernels down, each level in one pass over the kernels left (kept in
        // ascending order) rather than by sorting all kernels by size, which was serial.
        const std::size_t min_members = n / 50;
        double max_abs = 0.0;
#pragma omp parallel for schedule(static) reduction(max : max_abs)
        for (int64_t ii = 0; ii < static_cast<int64_t>(n); ++ii)
            max_abs = std::max(max_abs, ws.xs[static_cast<std::size_t>(ii)].cwiseAbs().maxCoeff());
        std::vector<uint32_t> rest(n), members, others;
        for (std::size_t i = 0; i < n; ++i)
            rest[i] = static_cast<uint32_t>(i);
        std::vector<CellSorted> levels;
        while (!rest.empty()) {
            double top = 0.0;
            for (uint32_t i : rest)
                top = std::max(top, semi[i]);
            members.clear();
            others.clear();
            for (uint32_t i : rest)
                (semi[i] > 0.5 * top ? members : others).push_back(i);
            if (members.size() < min_members) {
                // The min_members largest: by semi-axis descending, ties by index.
                std::vector<uint32_t> by_size = rest;
                const std::size_t m = std::min(min_members, by_size.size());
                const auto larger = [&](uint32_t a, uint32_t b) {
                    return semi[a] > semi[b] || (semi[a] == semi[b] && a < b);
                };
                std::nth_element(by_size.begin(),
                                 by_size.begin() + static_cast<std::ptrdiff_t>(m - 1),
                                 by_size.end(), larger);
                const uint32_t last = by_size[m - 1];
                members.clear();
                others.clear();
                for (uint32_t i : rest)
                    (i == last || larger(i, last) ? members : others).push_back(i);
            }
            levels.emplace_back(ws, det, semi, members, top, max_abs);
            rest.swap(others);
        }
#pragma omp parallel for schedule(dynamic, 256)
        for (int64_t ii = 0; ii < static_cast<int64_t>(n); ++ii) {
            const std::size_t i = static_cast<std::size_t>(ii);
            double rho = 0.0;
            for (const CellSorted& level : levels)
                rho += level.density(ws.xs[i]);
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
        model.bounds[o] =
            ellipsoid_bounds(model.centre[o].cast<double>(), model.G[o].cast<double>());
        // rho_i >= det(G_i) P(0) = det(G_i) > 0, so the coefficient is in (0, 1].
        model.coeff[o] = static_cast<float>(det[i] / ws.rho[i]);
        model.source_index[o] = i < ws.source.size() ? ws.source[i] : static_cast<uint32_t>(i);
    }
}

} // namespace fluidray::detail
