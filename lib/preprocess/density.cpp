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
    // Over the kernels `members` (non-empty), whose semi-axes are all <= radius.
    CellSorted(const Workspace& ws, const std::vector<double>& det, const std::vector<double>& semi,
               const std::vector<uint32_t>& members, double radius)
        : radius_(radius) {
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
        std::vector<std::pair<uint64_t, uint32_t>> order(n);
#pragma omp parallel for schedule(static)
        for (int64_t i = 0; i < static_cast<int64_t>(n); ++i)
            order[i] = {key_of(ws.xs[members[i]]), members[i]};
        std::sort(order.begin(), order.end());
        keys_.resize(n);
        near_.resize(n);
        far_.resize(n);
        row_start_.assign(static_cast<std::size_t>(dim_[1] * dim_[2]) + 1, 0);
        for (std::size_t k = 0; k < n; ++k)
            ++row_start_[order[k].first / dim_[0] + 1];
        for (std::size_t r = 1; r < row_start_.size(); ++r)
            row_start_[r] += row_start_[r - 1];
#pragma omp parallel for schedule(static)
        for (int64_t kk = 0; kk < static_cast<int64_t>(n); ++kk) {
            const std::size_t k = static_cast<std::size_t>(kk);
            const uint32_t j = order[k].second;
            keys_[k] = order[k].first;
            near_[k] = {ws.xs[j], semi[j] * semi[j]};
            far_[k] = {ws.G[j], det[j]};
        }
    }

    // Sum of det(G_j) P(||G_j (q - x_j)||) over the members whose support contains q.
    double density(const Eigen::Vector3d& q) const {
        const double r = radius_;
        const int64_t y0 = coord(q.y() - r, 1), y1 = coord(q.y() + r, 1);
        const int64_t z0 = coord(q.z() - r, 2), z1 = coord(q.z() + r, 2);
        const double r2 = r * r;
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
                const auto first = keys_.begin() + b, last = keys_.begin() + e;
                for (auto it = std::lower_bound(first, last, kb); it != last && *it <= ke; ++it) {
                    const std::size_t k = static_cast<std::size_t>(it - keys_.begin());
                    const Near& c = near_[k];
                    const Eigen::Vector3d d = q - c.p;
                    if (d.squaredNorm() > c.a2) continue;
                    const Far& f = far_[k];
                    const double q2 = (f.G * d).squaredNorm();
                    if (q2 < 1.0) rho += f.det * kernel_profile(std::sqrt(q2));
                }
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
    double radius_ = 0.0, cell_ = 1.0, inv_ = 1.0;
    int64_t dim_[3] = {1, 1, 1};
    std::vector<uint64_t> keys_;
    std::vector<uint32_t> row_start_;
    std::vector<Near> near_;
    std::vector<Far> far_;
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
        // measured best of {1.5, 2, 3} x {0, 2 %, 5 %} on the real frame.
        std::vector<uint32_t> by_size(n);
        for (std::size_t i = 0; i < n; ++i)
            by_size[i] = static_cast<uint32_t>(i);
        std::sort(by_size.begin(), by_size.end(), [&](uint32_t a, uint32_t b) {
            return semi[a] > semi[b] || (semi[a] == semi[b] && a < b);
        });
        const std::size_t min_members = n / 50;
        std::vector<CellSorted> levels;
        for (std::size_t k = 0; k < n;) {
            const double top = semi[by_size[k]];
            std::size_t e = k;
            while (e < n && (semi[by_size[e]] > 0.5 * top || e - k < min_members))
                ++e;
            std::vector<uint32_t> members(by_size.begin() + static_cast<std::ptrdiff_t>(k),
                                          by_size.begin() + static_cast<std::ptrdiff_t>(e));
            std::sort(members.begin(), members.end());
            levels.emplace_back(ws, det, semi, members, top);
            k = e;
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
