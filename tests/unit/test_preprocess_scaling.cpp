// Kernel scaling fit ks(h) (§4.2 "Determine kernel scaling factors"): lattice value, constant
// and polynomial paths, guards.
#include "kernels_fixture.hpp"
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

using namespace fluidray;
using namespace fluidray::test;

namespace {

// Sample CSR: the other particles within h_i of x_i, as the pipeline builds it.
void sample_all(const detail::Workspace& ws, const std::vector<uint32_t>& sample,
                std::vector<uint32_t>& off, std::vector<uint32_t>& idx) {
    off.assign(1, 0);
    idx.clear();
    for (uint32_t i : sample) {
        for (std::size_t j = 0; j < ws.size(); ++j)
            if (j != i && (ws.x[j] - ws.x[i]).norm() <= ws.h[i])
                idx.push_back(static_cast<uint32_t>(j));
        off.push_back(static_cast<uint32_t>(idx.size()));
    }
}

// Lattice points at least `depth` away from every face of an n^3 block.
std::vector<uint32_t> interior(int n, int depth) {
    std::vector<uint32_t> s;
    for (int z = depth; z < n - depth; ++z)
        for (int y = depth; y < n - depth; ++y)
            for (int x = depth; x < n - depth; ++x)
                s.push_back(static_cast<uint32_t>((z * n + y) * n + x));
    return s;
}

} // namespace

TEST_CASE("scaling: no inner particles gives the lattice value", "[preprocess][scaling]") {
    const PreprocessConfig cfg;
    auto ws = make_workspace(lattice_block(4, 4, 4, 0.4), std::vector<double>(64, 1.0), cfg);
    const auto c = detail::fit_scaling(ws, {}, {0}, {}, cfg);
    REQUIRE(c.fit == ScalingFit::Lattice);
    INFO("lattice fit relative to the closed form: " << c(1.0) / lattice_ks() - 1);
    REQUIRE(c(1.0) == Approx(lattice_ks()).epsilon(3e-15)); // measured 2.2e-16
    REQUIRE(c(123.0) == Approx(lattice_ks()).epsilon(3e-15));
    REQUIRE_FALSE(c.note.empty());
}

TEST_CASE("scaling: one h gives a constant equal to the lattice value on a lattice",
          "[preprocess][scaling]") {
    const PreprocessConfig cfg;
    for (double h : {1e-6, 1.0, 1e3}) {
        INFO("h = " << h);
        const int n = 9;
        auto ws =
            make_workspace(lattice_block(n, n, n, 0.4 * h), std::vector<double>(n * n * n, h), cfg);
        const auto s = interior(n, 3);
        std::vector<uint32_t> off, idx;
        sample_all(ws, s, off, idx);
        const auto c = detail::fit_scaling(ws, s, off, idx, cfg);
        REQUIRE(c.fit == ScalingFit::Constant);
        REQUIRE(c.coeffs.size() == 1);
        INFO("constant fit relative to the closed form: " << c(h) / lattice_ks() - 1);
        REQUIRE(c(h) == Approx(lattice_ks()).epsilon(5e-15)); // measured <= 4.4e-16
    }
}

TEST_CASE("scaling: variable h gives a positive polynomial close to the samples",
          "[preprocess][scaling]") {
    PreprocessConfig cfg;
    const uint64_t seed = 3;
    INFO("seed " << seed);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> U(0.8, 1.3);
    // Jittered lattice at spacing 0.4 with h_i in [0.8, 1.3]. In units of h a continuum
    // would give one C for every h; the discrete sum does not: with fewer neighbours (small
    // h) the particle's own weight w_ii = 1 at zero offset counts for more, C shrinks and
    // k_s grows.
    const int n = 14;
    auto pts = lattice_block(n, n, n, 0.4);
    std::normal_distribution<double> N(0.0, 0.02);
    for (auto& p : pts)
        p += Eigen::Vector3d(N(rng), N(rng), N(rng));
    std::vector<double> h(pts.size());
    for (auto& x : h)
        x = U(rng);
    auto ws = make_workspace(pts, h, cfg);
    const auto s = interior(n, 4);
    std::vector<uint32_t> off, idx;
    sample_all(ws, s, off, idx);
    const auto c = detail::fit_scaling(ws, s, off, idx, cfg);
    INFO("note: " << c.note);
    REQUIRE(c.fit == ScalingFit::Polynomial);
    REQUIRE(c.coeffs.size() == 5);
    REQUIRE(c(0.8) > c(1.3));
    // Mean relative deviation of the individual samples from the curve: the scatter of k_s
    // at one h is a few percent on this jittered lattice.
    double dev = 0.0;
    for (std::size_t k = 0; k < s.size(); ++k) {
        const uint32_t i = s[k];
        // Eq. 5-7 here, not the library's accumulator: the particle itself with w = 1, the
        // others with 1 - (d/h)^3, offsets in units of h.
        double sw = 1.0;
        Eigen::Vector3d sm = Eigen::Vector3d::Zero();
        Eigen::Matrix3d ss = Eigen::Matrix3d::Zero();
        for (uint32_t m = off[k]; m < off[k + 1]; ++m) {
            const Eigen::Vector3d u = (ws.x[idx[m]] - ws.x[i]) / ws.h[i];
            const double w = std::max(0.0, 1.0 - std::pow(u.norm(), 3));
            sw += w;
            sm += w * u;
            ss += w * u * u.transpose();
        }
        const Eigen::Matrix3d C = ss / sw - (sm / sw) * (sm / sw).transpose();
        const double ks = std::pow(C.determinant(), -1.0 / 3.0);
        dev += std::abs(c(ws.h[i]) / ks - 1.0);
    }
    dev /= s.size();
    INFO("mean relative deviation " << dev);
    REQUIRE(dev < 0.02); // measured 0.0105, the samples' own scatter about the curve
    // Clamped outside the sampled range, positive over and beyond the frame's h.
    INFO("clamped ends: " << c(0.01) - c(c.t_lo * c.h_avg) << ", "
                          << c(100.0) - c(c.t_hi * c.h_avg));
    REQUIRE(c(0.01) == c(c.t_lo * c.h_avg)); // measured equal: t is clamped before evaluating
    REQUIRE(c(100.0) == c(c.t_hi * c.h_avg));
    for (double x = 0.5; x < 2.0; x += 0.01)
        REQUIRE(c(x) > 0.0);
}

TEST_CASE("scaling: degenerate samples and bad CSR", "[preprocess][scaling]") {
    const PreprocessConfig cfg;
    // Samples whose neighbourhoods are coplanar: det(C) = 0, unusable -> lattice fallback.
    std::vector<Eigen::Vector3d> pts;
    for (int y = 0; y < 6; ++y)
        for (int x = 0; x < 6; ++x)
            pts.emplace_back(0.4 * x, 0.4 * y, 0.0);
    auto ws = make_workspace(pts, std::vector<double>(pts.size(), 1.0), cfg);
    std::vector<uint32_t> s = {14, 15}, off, idx;
    sample_all(ws, s, off, idx);
    auto c = detail::fit_scaling(ws, s, off, idx, cfg);
    REQUIRE(c.fit == ScalingFit::Lattice);
    REQUIRE(std::isfinite(c(1.0)));
    REQUIRE(c(1.0) > 0.0);
    REQUIRE_THROWS_WITH(detail::fit_scaling(ws, s, {0}, idx, cfg),
                        Catch::Contains("sample_nb_offset"));
    idx[0] = 999;
    REQUIRE_THROWS_WITH(detail::fit_scaling(ws, s, off, idx, cfg),
                        Catch::Contains("sample_nb_index"));
}
