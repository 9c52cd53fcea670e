// Densities, coefficients and bounds (eq. 2, 11): a normalised field on a lattice block,
// tight ellipsoid boxes, ghosts left out of the model.
#include "kernels_fixture.hpp"
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

using namespace fluidray;
using namespace fluidray::test;

namespace {

Eigen::Matrix3d random_spd(std::mt19937_64& rng) {
    std::normal_distribution<double> N;
    Eigen::Matrix3d A;
    for (int k = 0; k < 9; ++k)
        A(k) = N(rng);
    Eigen::HouseholderQR<Eigen::Matrix3d> qr(A);
    Eigen::Matrix3d Q = qr.householderQ();
    std::uniform_real_distribution<double> U(0.2, 5.0);
    const Eigen::Vector3d l(U(rng), U(rng), U(rng));
    return Q * l.asDiagonal() * Q.transpose();
}

struct Block {
    detail::Workspace ws;
    SurfaceModel model;
    int n;
    double h;
};

Block lattice_model(int n, double h) {
    const PreprocessConfig cfg;
    Block b{make_workspace(lattice_block(n, n, n, 0.4 * h), std::vector<double>(n * n * n, h), cfg),
            {},
            n,
            h};
    detail::compute_kernels(b.ws, constant_scaling(lattice_ks(), h), cfg);
    detail::compute_density_and_model(b.ws, cfg, b.model);
    return b;
}

} // namespace

TEST_CASE("ellipsoid bounds are tight: the extreme points touch every face",
          "[preprocess][density]") {
    const uint64_t seed = 5;
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> U(-10, 10);
    double worst = 0.0; // |bound - exact extreme| / max(1, |c_k|)
    for (int trial = 0; trial < 500; ++trial) {
        INFO("seed " << seed << " trial " << trial);
        const Eigen::Matrix3d G = random_spd(rng);
        const Eigen::Vector3d c(U(rng), U(rng), U(rng));
        const AABB b = detail::ellipsoid_bounds(c, G);
        const Eigen::Matrix3d Gi = G.inverse();
        for (int k = 0; k < 3; ++k) {
            // x* = c ± G^-1 u*, u* = G^-T e_k / |G^-T e_k| maximises x_k on the ellipsoid.
            const Eigen::Vector3d u = Gi.transpose().col(k).normalized();
            const Eigen::Vector3d hi = c + Gi * u, lo = c - Gi * u;
            REQUIRE((G * (hi - c)).norm() == Approx(1.0).epsilon(1e-14)); // the oracle itself
            const double ext = std::max(1.0, std::abs(c(k)));
            worst = std::max(
                {worst, std::abs(b.hi(k) - hi(k)) / ext, std::abs(b.lo(k) - lo(k)) / ext});
            REQUIRE(b.hi(k) >= hi(k)); // conservative (rounded outward)
            REQUIRE(b.lo(k) <= lo(k));
        }
        // Random points on the surface stay inside.
        std::normal_distribution<double> N;
        for (int s = 0; s < 20; ++s) {
            const Eigen::Vector3d u = Eigen::Vector3d(N(rng), N(rng), N(rng)).normalized();
            const Eigen::Vector3d x = c + Gi * u;
            for (int k = 0; k < 3; ++k) {
                REQUIRE(x(k) <= b.hi(k));
                REQUIRE(x(k) >= b.lo(k));
            }
        }
    }
    INFO("seed " << seed << " worst bound slack relative to max(1, |c|) " << worst);
    REQUIRE(worst <= 4e-6); // measured 3.6e-7 (float rounding, outward)
}

TEST_CASE("lattice block: phi = 1 deep inside, 0 outside every support", "[preprocess][density]") {
    for (double h : {1e-3, 1.0, 1e3}) {
        INFO("h = " << h);
        const int n = 14;
        const Block b = lattice_model(n, h);
        const SurfaceModel& m = b.model;
        REQUIRE(m.thick_count() == std::size_t(n) * n * n);
        for (std::size_t i = 0; i < m.thick_count(); ++i) {
            REQUIRE(std::isfinite(m.coeff[i]));
            REQUIRE(m.coeff[i] > 0.0f);
            REQUIRE(m.coeff[i] <= 1.0f);
            REQUIRE(m.source_index[i] == i);
        }
        // phi(x_i) = sum_j W_j(x_i)/rho_j while rho_i = sum_j W_j(x_i): exactly 1 where every
        // rho_j seen from x_i is the full-lattice one (depth >= 2 h + a spacing), and within
        // 4 % at depth >= 1.2 h, where some of the rho_j belong to kernels near the faces
        // (smaller rho, larger coefficient: phi slightly above 1).
        double worst_near = 0.0, worst_deep = 0.0;
        for (int z = 0; z < n; ++z)
            for (int y = 0; y < n; ++y)
                for (int x = 0; x < n; ++x) {
                    const int depth = std::min({x, y, z, n - 1 - x, n - 1 - y, n - 1 - z});
                    if (depth < 3) continue;
                    const std::size_t i = (std::size_t(z) * n + y) * n + x;
                    const double phi = model_field(m, b.ws.xs[i]);
                    if (depth >= 6) worst_deep = std::max(worst_deep, std::abs(phi - 1.0));
                    worst_near = std::max(worst_near, std::abs(phi - 1.0));
                }
        INFO("worst |phi - 1| at depth >= 1.2 h: " << worst_near << ", at depth >= 2.4 h: "
                                                   << worst_deep);
        REQUIRE(worst_deep <= 6e-6); // measured <= 5.8e-7 over the three h
        REQUIRE(worst_near < 0.04);  // measured 0.0351 at every h
        // Outside every support: beyond the largest semi-axis from the block.
        const double far = 0.4 * h * (n - 1) + 1.01 * h;
        REQUIRE(model_field(m, Eigen::Vector3d(far, 0.5 * far, 0.5 * far)) == 0.0);
        REQUIRE(model_field(m, Eigen::Vector3d(-1.01 * h, 0, 0)) == 0.0);
        const AABB all = m.bounds_all();
        REQUIRE(model_field(m, all.hi.cast<double>() + Eigen::Vector3d::Constant(1e-3 * h)) ==
                0.0);
    }
}

TEST_CASE("density: rho is the sum over containing ellipsoids, brute force agrees",
          "[preprocess][density]") {
    const PreprocessConfig cfg;
    const uint64_t seed = 9;
    INFO("seed " << seed);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> U(0, 3);
    std::uniform_real_distribution<double> H(0.5, 1.5);
    std::vector<Eigen::Vector3d> pts(600);
    std::vector<double> h(pts.size());
    for (auto& p : pts)
        p = Eigen::Vector3d(U(rng), U(rng), U(rng));
    for (auto& x : h)
        x = H(rng);
    auto ws = make_workspace(pts, h, cfg);
    // Variable h: the gather radius must still find every containing ellipsoid.
    detail::compute_kernels(ws, constant_scaling(lattice_ks()), cfg);
    // Half of them ghosts: they count for rho but are not in the model.
    for (std::size_t i = 0; i < ws.size(); i += 2)
        ws.ghost[i] = 1;
    SurfaceModel m;
    detail::compute_density_and_model(ws, cfg, m);
    REQUIRE(m.thick_count() == pts.size() / 2);
    const std::vector<double> rho = oracle::densities(ws.xs, ws.G, ws.size());
    double rho_err = 0.0, coeff_err = 0.0, centre_err = 0.0;
    for (std::size_t i = 0; i < ws.size(); ++i)
        rho_err = std::max(rho_err, std::abs(ws.rho[i] / rho[i] - 1.0));
    for (std::size_t o = 0; o < m.thick_count(); ++o) {
        const uint32_t i = m.source_index[o];
        REQUIRE(i % 2 == 1);
        coeff_err =
            std::max(coeff_err, std::abs(m.coeff[o] / (ws.G[i].determinant() / rho[i]) - 1));
        centre_err = std::max(centre_err, (m.centre[o].cast<double>() - ws.xs[i]).norm());
    }
    // The model stores floats: coefficients and centres to float rounding.
    INFO("relative rho error " << rho_err << ", coefficient " << coeff_err << ", centre "
                               << centre_err);
    REQUIRE(rho_err <= 3e-13);    // measured 2.7e-14
    REQUIRE(coeff_err <= 6e-7);   // measured 5.8e-8
    REQUIRE(centre_err <= 1e-6);  // measured 1.6e-7
}

TEST_CASE("density: exact with kernel sizes spread over six decades", "[preprocess][density]") {
    // Hand-made kernels (no neighbourhoods needed): spheres and ellipsoids with semi-axes from
    // 1e-3 to 1e3 mixed in one box, so that the gather runs over many levels.
    const PreprocessConfig cfg;
    const uint64_t seed = 17;
    INFO("seed " << seed);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> U(0, 1);
    detail::Workspace ws;
    const std::size_t n = 800;
    for (std::size_t i = 0; i < n; ++i) {
        const double scale = std::pow(10.0, -3.0 + 6.0 * U(rng));
        ws.xs.emplace_back(20 * U(rng), 20 * U(rng), 20 * U(rng));
        if (i % 7 == 0) ws.xs.back() = ws.xs[i / 2]; // coincident centres
        Eigen::Matrix3d G = random_spd(rng) / scale;
        ws.G.push_back(0.5 * (G + G.transpose()));
    }
    ws.x = ws.xs;
    ws.n_thick = n;
    ws.h.assign(n, 1.0);
    ws.ghost.assign(n, 0);
    SurfaceModel m;
    detail::compute_density_and_model(ws, cfg, m);
    const std::vector<double> rho = oracle::densities(ws.xs, ws.G, n);
    double rho_err = 0.0;
    for (std::size_t i = 0; i < n; ++i)
        rho_err = std::max(rho_err, std::abs(ws.rho[i] / rho[i] - 1.0));
    INFO("relative rho error " << rho_err);
    REQUIRE(rho_err <= 3e-13); // measured 2.8e-14
}
