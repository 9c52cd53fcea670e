// Independent oracles for the unit tests, written from the paper's formulas and nothing in lib/:
// the profile P, its iso radius, the field, densities, neighbour sets and the lattice k_s.
#pragma once
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace fluidray::oracle {

// P(x) = 1 - (6x^5 - 15x^4 + 10x^3) on [0, 1], 0 beyond (paper §4.1), term by term as printed.
inline double P(double x) {
    if (x < 0.0) x = 0.0;
    if (x >= 1.0) return 0.0;
    return 1.0 - (6.0 * std::pow(x, 5) - 15.0 * std::pow(x, 4) + 10.0 * std::pow(x, 3));
}

// q in [0, 1] with P(q) = level, for level in (0, 1): P falls monotonically (P' = -30 x^2 (x-1)^2
// < 0 inside), so bisection to the last bit. An isotropic kernel G = I / a with coefficient c
// has the iso surface c P(|r| / a) = iso at |r| = a * iso_root(iso / c).
inline double iso_root(double level) {
    double lo = 0.0, hi = 1.0;
    for (int i = 0; i < 200 && hi - lo > 0.0; ++i) {
        const double mid = 0.5 * (lo + hi);
        if (mid <= lo || mid >= hi) break;
        (P(mid) > level ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
}

// The field of eq. 1 at x: sum_i c_i P(|G_i (x - x_i)|), any centre/matrix/coefficient types.
template <class Centres, class Matrices, class Coeffs>
double field(const Centres& centre, const Matrices& G, const Coeffs& coeff, std::size_t n,
             const Eigen::Vector3d& x) {
    double phi = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        const Eigen::Vector3d r = x - centre[i].template cast<double>();
        phi += double(coeff[i]) * P((G[i].template cast<double>() * r).norm());
    }
    return phi;
}

// rho_i of eq. 2 by the O(n^2) sum over every kernel j, i itself included.
template <class Centres, class Matrices>
std::vector<double> densities(const Centres& centre, const Matrices& G, std::size_t n) {
    std::vector<double> det(n), rho(n, 0.0);
    for (std::size_t j = 0; j < n; ++j)
        det[j] = G[j].template cast<double>().determinant();
    for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = 0; j < n; ++j) {
            const Eigen::Vector3d r =
                (centre[i].template cast<double>() - centre[j].template cast<double>());
            rho[i] += det[j] * P((G[j].template cast<double>() * r).norm());
        }
    return rho;
}

// Indices j with |x_j - q| <= r, ascending, by checking every point.
inline std::vector<uint32_t> within(const std::vector<Eigen::Vector3d>& x, const Eigen::Vector3d& q,
                                    double r) {
    std::vector<uint32_t> out;
    for (std::size_t j = 0; j < x.size(); ++j)
        if ((x[j] - q).squaredNorm() <= r * r) out.push_back(static_cast<uint32_t>(j));
    return out;
}

// For every i, the indices j with |x_j - x_i| <= r_i (i itself included), ascending: every
// pair whose x coordinates differ by at most r_i is checked in double, found by a sweep over
// the points sorted by x (a pair farther apart in x cannot be within r_i). No cells, no hashing.
inline std::vector<std::vector<uint32_t>> all_within(const std::vector<Eigen::Vector3d>& x,
                                                     const std::vector<double>& r) {
    const std::size_t n = x.size();
    std::vector<uint32_t> order(n);
    for (std::size_t k = 0; k < n; ++k)
        order[k] = static_cast<uint32_t>(k);
    std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
        return x[a].x() < x[b].x() || (x[a].x() == x[b].x() && a < b);
    });
    std::vector<std::vector<uint32_t>> rows(n);
    for (std::size_t k = 0; k < n; ++k) {
        const uint32_t i = order[k];
        const double ri = r[i];
        auto visit = [&](std::size_t m) {
            const uint32_t j = order[m];
            if ((x[j] - x[i]).squaredNorm() <= ri * ri) rows[i].push_back(j);
        };
        for (std::size_t m = k + 1; m-- > 0 && x[order[m]].x() >= x[i].x() - ri;)
            visit(m);
        for (std::size_t m = k + 1; m < n && x[order[m]].x() <= x[i].x() + ri; ++m)
            visit(m);
        std::sort(rows[i].begin(), rows[i].end());
    }
    return rows;
}

// k_s = det(C)^(-1/3) of a full simple-cubic neighbourhood at spacing 0.4 h within h, C in
// units of h (docs/ALGORITHM.md §4), in closed form. The offsets are u = 0.4 (a, b, c) with
// s = a^2 + b^2 + c^2 <= 6.25; the weight of eq. 5 is w(s) = 1 - (0.4 sqrt(s))^3, the particle
// itself (s = 0) weighs 1. By the lattice's symmetry the weighted mean is 0 and C = c I with
// c = sum_s N(s) w(s) 0.16 s / 3 / sum_s N(s) w(s), N(s) the number of integer points on the
// sphere a^2 + b^2 + c^2 = s: N = 1, 6, 12, 8, 6, 24, 24 for s = 0..6 (81 points). Then
// det(C)^(-1/3) = 1 / c.
inline double lattice_ks_closed_form() {
    const int N[7] = {1, 6, 12, 8, 6, 24, 24};
    double sw = 0.0, sws = 0.0;
    for (int s = 0; s <= 6; ++s) {
        const double d = 0.4 * std::sqrt(double(s));
        const double w = 1.0 - d * d * d;
        sw += N[s] * w;
        sws += N[s] * w * 0.16 * s / 3.0;
    }
    return sw / sws;
}

} // namespace fluidray::oracle
