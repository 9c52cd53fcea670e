// Kernel scaling factors ks(h) (paper §4.2 "Determine kernel scaling factors"): k_s =
// det(C)^(-1/3) of sampled inner particles, bucketed over h, least-squares polynomial.
#include "fluidray/error.hpp"
#include "preprocess/eigen.hpp"
#include "preprocess/workspace.hpp"
#include <Eigen/Dense>
#include <atomic>
#include <cmath>
#include <limits>
#include <string>

namespace fluidray::detail {

namespace {

// Smallest over largest eigenvalue of a sampled covariance below which it is taken as flat
// (axes more than 100:1): an inner particle's neighbourhood is never that thin.
constexpr double kFullRankRatio = 1e-4;

bool usable(double k) {
    return k > 0.0 && std::isfinite(k);
}

// Binomial coefficients for expanding the fit in the centred variable back into powers of t.
double binomial(int n, int k) {
    double r = 1.0;
    for (int i = 1; i <= k; ++i)
        r = r * (n - k + i) / i;
    return r;
}

ScalingCurve constant_curve(double value, double h_avg, ScalingFit fit, std::string note) {
    ScalingCurve c;
    c.fit = fit;
    c.coeffs = {value};
    c.h_avg = h_avg;
    c.note = std::move(note);
    return c;
}

} // namespace

std::vector<double> sample_scaling_factors(const Workspace& ws, const std::vector<uint32_t>& sample,
                                           const std::vector<uint32_t>& sample_nb_offset,
                                           const std::vector<uint32_t>& sample_nb_index) {
    const std::size_t total = ws.size();
    if (sample_nb_offset.size() != sample.size() + 1 ||
        (!sample.empty() && sample_nb_offset.back() != sample_nb_index.size()))
        throw Error(Stage::Scaling, "sample_nb_offset must have sample.size() + 1 entries ending "
                                    "at sample_nb_index.size()");
    if (ws.h.size() != total) throw Error(Stage::Scaling, "workspace h does not match x");
    for (std::size_t s = 0; s < sample.size(); ++s)
        if (sample[s] >= total)
            throw Error(Stage::Scaling, "sample[" + std::to_string(s) + "] = " +
                                            std::to_string(sample[s]) + " is out of range");

    // k_s of each sampled particle: its covariance over the neighbours within h_i (original
    // positions, i included, weight of eq. 5), in units of h_i so that k_s is dimensionless
    // and G comes out as I/h for a full neighbourhood.
    const std::size_t m = sample.size();
    std::vector<double> ksv(m, 0.0);
    std::atomic<int64_t> bad_index{-1};
    const double r2 = kernel_radius * kernel_radius;
#pragma omp parallel for schedule(dynamic, 64)
    for (int64_t ss = 0; ss < static_cast<int64_t>(m); ++ss) {
        const uint32_t i = sample[static_cast<std::size_t>(ss)];
        const double h = ws.h[i];
        if (!(h > 0.0) || !std::isfinite(h)) continue;
        const double inv_h = 1.0 / h;
        WeightedCovariance acc;
        acc.add(Eigen::Vector3d::Zero(), 1.0);
        for (uint32_t k = sample_nb_offset[ss]; k < sample_nb_offset[ss + 1]; ++k) {
            const uint32_t j = sample_nb_index[k];
            if (j >= total) {
                bad_index.store(k);
                continue;
            }
            if (j == i) continue;
            const Eigen::Vector3d u = (ws.x[j] - ws.x[i]) * inv_h;
            const double q2 = u.squaredNorm() / r2;
            if (!(q2 <= 1.0)) continue;
            acc.add(u, covariance_weight(q2));
        }
        // Only a neighbourhood that fills all three directions measures k_s: of a flat or
        // linear one (an "inner" particle of a one-layer sheet, of a line) det(C) is rounding
        // noise, and its k_s of 1e6 and more stretched every kernel to 1e5 h and beyond.
        const Eigen::Matrix3d C = acc.covariance();
        Eigen::Vector3d sigma;
        Eigen::Matrix3d R;
        const bool full_rank = symmetric_eigen(C, EigenSolver::Iterative, sigma, R) &&
                               sigma(2) > kFullRankRatio * sigma(0);
        const double det = C.determinant();
        ksv[ss] = full_rank && det > 0.0 ? std::pow(det, -1.0 / 3.0) : 0.0;
    }
    if (bad_index.load() >= 0)
        throw Error(Stage::Scaling,
                    "sample_nb_index[" + std::to_string(bad_index.load()) + "] is out of range");
    return ksv;
}

ScalingCurve fit_scaling(const Workspace& ws, const std::vector<uint32_t>& sample,
                         const std::vector<uint32_t>& sample_nb_offset,
                         const std::vector<uint32_t>& sample_nb_index,
                         const PreprocessConfig& config) {
    const std::vector<double> ksv =
        sample_scaling_factors(ws, sample, sample_nb_offset, sample_nb_index);
    std::vector<double> hs(sample.size());
    for (std::size_t s = 0; s < sample.size(); ++s)
        hs[s] = ws.h[sample[s]];
    double h_min = std::numeric_limits<double>::infinity(), h_max = 0.0;
    for (double h : ws.h)
        if (h > 0.0 && std::isfinite(h)) h_min = std::min(h_min, h), h_max = std::max(h_max, h);
    return fit_scaling_pairs(hs, ksv, ws.h_avg, h_min, h_max, config);
}

ScalingCurve fit_scaling_pairs(const std::vector<double>& hs, const std::vector<double>& ksv,
                               double h_avg, double h_min, double h_max,
                               const PreprocessConfig& config) {
    if (!(h_avg > 0.0) || !std::isfinite(h_avg)) h_avg = 1.0;
    const std::size_t m = hs.size();
    if (ksv.size() != m) throw Error(Stage::Scaling, "one k_s per sampled h is needed");
    // Usable (t, k_s) pairs; t = h / h_avg.
    std::vector<double> ts, kv;
    for (std::size_t s = 0; s < m; ++s)
        if (usable(ksv[s]) && hs[s] > 0.0 && std::isfinite(hs[s])) {
            ts.push_back(hs[s] / h_avg);
            kv.push_back(ksv[s]);
        }
    if (ts.empty())
        return constant_curve(lattice_scaling(), h_avg, ScalingFit::Lattice,
                              m == 0 ? "no inner particles: lattice value"
                                     : "no sampled inner particle had a full-rank covariance: "
                                       "lattice value");

    double t_lo = ts[0], t_hi = ts[0];
    for (double t : ts) {
        t_lo = std::min(t_lo, t);
        t_hi = std::max(t_hi, t);
    }

    // Average into buckets over [t_lo, t_hi].
    const int nb = std::max(1, config.scaling_buckets);
    std::vector<double> bt(nb, 0.0), bk(nb, 0.0);
    std::vector<int> bn(nb, 0);
    const double span = t_hi - t_lo;
    const bool one_h = !(span > 1e-12 * t_hi);
    for (std::size_t s = 0; s < ts.size(); ++s) {
        int b = one_h ? 0 : static_cast<int>(std::floor((ts[s] - t_lo) / span * nb));
        b = std::min(std::max(b, 0), nb - 1);
        bt[b] += ts[s];
        bk[b] += kv[s];
        ++bn[b];
    }
    std::vector<double> xt, yk;
    for (int b = 0; b < nb; ++b)
        if (bn[b] > 0) {
            xt.push_back(bt[b] / bn[b]);
            yk.push_back(bk[b] / bn[b]);
        }
    const int nonempty = static_cast<int>(xt.size());
    double kmean = 0.0, kmin = yk[0], kmax = yk[0];
    for (double k : yk) {
        kmean += k;
        kmin = std::min(kmin, k);
        kmax = std::max(kmax, k);
    }
    kmean /= nonempty;
    const int degree = std::min(std::max(config.scaling_degree, 0), nonempty - 1);
    if (one_h || degree == 0)
        return constant_curve(kmean, h_avg, ScalingFit::Constant,
                              one_h ? "one distinct h: constant"
                                    : "one non-empty bucket: constant");

    // Least squares in the centred variable u = (t - c) / w in [-1, 1] (a well-conditioned
    // Vandermonde matrix), solved by column-pivoting QR, then expanded into powers of t.
    const double c = 0.5 * (t_lo + t_hi), w = 0.5 * (t_hi - t_lo);
    Eigen::MatrixXd A(nonempty, degree + 1);
    Eigen::VectorXd y(nonempty);
    for (int r = 0; r < nonempty; ++r) {
        const double u = (xt[r] - c) / w;
        double p = 1.0;
        for (int k = 0; k <= degree; ++k, p *= u)
            A(r, k) = p;
        y(r) = yk[r];
    }
    const Eigen::VectorXd a = A.colPivHouseholderQr().solve(y);
    ScalingCurve curve;
    curve.fit = ScalingFit::Polynomial;
    curve.h_avg = h_avg;
    curve.t_lo = t_lo;
    curve.t_hi = t_hi;
    curve.coeffs.assign(degree + 1, 0.0);
    for (int k = 0; k <= degree; ++k)
        for (int l = 0; l <= k; ++l)
            curve.coeffs[l] += a(k) * std::pow(w, -k) * binomial(k, l) * std::pow(-c, k - l);

    // Guard: ks must be positive, finite and plausible (within a factor 2 of the sampled
    // bucket values) over the sampled range and at every h of the frame (the curve clamps t
    // to the sampled range, so that covers all h).
    bool ok = a.allFinite();
    const auto plausible = [&](double k) {
        return usable(k) && k >= 0.5 * kmin && k <= 2.0 * kmax;
    };
    for (int s = 0; ok && s <= 256; ++s)
        ok = plausible(curve(h_avg * (t_lo + span * s / 256.0)));
    if (ok && h_min > 0.0 && std::isfinite(h_min)) ok = plausible(curve(h_min));
    if (ok && h_max > 0.0 && std::isfinite(h_max)) ok = plausible(curve(h_max));
    if (!ok)
        return constant_curve(kmean, h_avg, ScalingFit::Constant,
                              "polynomial fit not positive/plausible over the frame's h: "
                              "constant mean of the buckets");
    return curve;
}

} // namespace fluidray::detail
