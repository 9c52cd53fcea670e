// Anisotropic kernels (eq. 6–10): lattice interior and faces, isolated kernels, the eigen
// solver on degenerate covariances.
#include "kernels_fixture.hpp"
#include "preprocess/eigen.hpp"
#include <catch2/catch.hpp>
#include <cmath>
#include <iomanip>
#include <random>

using namespace fluidray;
using namespace fluidray::test;

namespace {

// Index of the lattice point (x, y, z) in lattice_block order.
std::size_t at(int x, int y, int z, int n) {
    return (static_cast<std::size_t>(z) * n + y) * n + x;
}

Eigen::Matrix3d random_rotation(std::mt19937_64& rng) {
    std::normal_distribution<double> N;
    Eigen::Matrix3d A;
    for (int k = 0; k < 9; ++k)
        A(k) = N(rng);
    Eigen::HouseholderQR<Eigen::Matrix3d> qr(A);
    Eigen::Matrix3d Q = qr.householderQ();
    if (Q.determinant() < 0) Q.col(0) = -Q.col(0);
    return Q;
}

} // namespace

TEST_CASE("lattice k_s is det(C)^(-1/3) of the full lattice neighbourhood",
          "[preprocess][kernels]") {
    // From first principles: every point of the simple-cubic lattice at the paper's ideal
    // spacing 0.4 h within h (the particle itself with w = 1), eq. 5 weights 1 - (d/h)^3, the
    // weighted mean and covariance of eq. 6-7 in units of h, k_s = det(C)^(-1/3).
    double sw = 0.0;
    Eigen::Vector3d s = Eigen::Vector3d::Zero();
    Eigen::Matrix3d ss = Eigen::Matrix3d::Zero();
    int points = 0;
    for (int a = -3; a <= 3; ++a)
        for (int b = -3; b <= 3; ++b)
            for (int c = -3; c <= 3; ++c) {
                const Eigen::Vector3d u = 0.4 * Eigen::Vector3d(a, b, c);
                if (u.norm() > 1.0) continue;
                const double w = 1.0 - std::pow(u.norm(), 3);
                sw += w;
                s += w * u;
                ss += w * u * u.transpose();
                ++points;
            }
    const Eigen::Vector3d mean = s / sw;
    const Eigen::Matrix3d C = ss / sw - mean * mean.transpose();
    const double ks_sum = std::pow(C.determinant(), -1.0 / 3.0);
    const double ks_closed = lattice_ks(); // 1/c with C = c I, shell by shell (oracles.hpp)
    const double ks = detail::lattice_scaling();
    INFO(std::setprecision(17) << "points " << points << " ks: library " << ks << " lattice sum "
                               << ks_sum << " closed form " << ks_closed << " |mean| "
                               << mean.norm() << " |C - c I| "
                               << (C - C(0, 0) * Eigen::Matrix3d::Identity()).norm());
    REQUIRE(points == 81);
    REQUIRE(mean.norm() <= 2e-16);                                        // measured 1.4e-17
    REQUIRE((C - C(0, 0) * Eigen::Matrix3d::Identity()).norm() <= 1e-15); // isotropic: 6.2e-17
    REQUIRE(std::abs(ks_sum - ks_closed) <= 3e-15 * ks_closed);           // measured 2.7e-16
    REQUIRE(std::abs(ks - ks_closed) <= 3e-15 * ks_closed);               // measured 2.7e-16
    REQUIRE(std::abs(ks_closed - 6.45909) <= 5e-6); // docs/ALGORITHM.md prints 6 digits
}

TEST_CASE("lattice block: interior kernels are I/h, top-face kernels flatten",
          "[preprocess][kernels]") {
    const PreprocessConfig cfg;
    for (double h : {1e-6, 0.01, 1.0, 1e3}) {
        INFO("h = " << h);
        const int n = 12;
        auto ws =
            make_workspace(lattice_block(n, n, n, 0.4 * h), std::vector<double>(n * n * n, h), cfg);
        detail::compute_kernels(ws, constant_scaling(lattice_ks(), h), cfg);
        // Interior: a full neighbourhood within h (depth >= 3 spacings = 1.2 h): G = I / h.
        double interior_err = 0.0;
        for (int z = 3; z < n - 3; ++z)
            for (int y = 3; y < n - 3; ++y)
                for (int x = 3; x < n - 3; ++x) {
                    const auto i = at(x, y, z, n);
                    REQUIRE(ws.degenerate[i] == 0);
                    const Eigen::Vector3d a = semi_axes(ws.G[i]) / h;
                    interior_err = std::max(interior_err, (a - Eigen::Vector3d::Ones()).norm());
                }
        // Middle of the top face against eq. 6-9 evaluated here: the half-lattice
        // neighbourhood (offsets 0.4 (a, b, c), c <= 0, within h, the particle itself w = 1) has a
        // diagonal covariance diag(cx, cx, cz) by symmetry; sigma_3 is clamped to sigma_1 / k_r
        // and the semi-axes are h k_s (sigma_1, sigma_2, sigma~_3), the shortest along e_z.
        double sw = 0.0;
        Eigen::Vector3d sm = Eigen::Vector3d::Zero();
        Eigen::Matrix3d ss = Eigen::Matrix3d::Zero();
        for (int a = -2; a <= 2; ++a)
            for (int b = -2; b <= 2; ++b)
                for (int c = -2; c <= 0; ++c) {
                    const Eigen::Vector3d u = 0.4 * Eigen::Vector3d(a, b, c);
                    if (u.norm() > 1.0) continue;
                    const double w = 1.0 - std::pow(u.norm(), 3);
                    sw += w;
                    sm += w * u;
                    ss += w * u * u.transpose();
                }
        const Eigen::Vector3d mean = sm / sw;
        const Eigen::Matrix3d C = ss / sw - mean * mean.transpose();
        const double cx = C(0, 0), cz = C(2, 2);
        REQUIRE(cx > cz);
        const Eigen::Vector3d want =
            lattice_ks() * Eigen::Vector3d(cx, cx, std::max(cz, cx / cfg.k_r));
        const auto i = at(n / 2, n / 2, n - 1, n);
        REQUIRE(ws.degenerate[i] == 0);
        Eigen::Matrix3d dirs;
        const Eigen::Vector3d a = semi_axes(ws.G[i], &dirs) / h;
        const double face_err = (a - want).norm() / want.norm();
        const double normal_err = 1.0 - std::abs(dirs.col(2).dot(Eigen::Vector3d::UnitZ()));
        INFO("interior |semi-axes/h - 1| " << interior_err << "; top face semi-axes / h "
                                           << a.transpose() << " vs " << want.transpose()
                                           << ", relative error " << face_err
                                           << ", 1 - |n . e_z| " << normal_err);
        REQUIRE(interior_err <= 2e-14); // measured <= 2.0e-15 over the four h
        REQUIRE(face_err <= 5e-15);     // measured <= 5.1e-16
        REQUIRE(normal_err <= 1e-15);   // measured 0
        // Edge and corner particles too: bounded anisotropy, positive definite.
        double worst_ratio = 0.0;
        for (std::size_t j = 0; j < ws.n_thick; ++j) {
            REQUIRE(positive_definite(ws.G[j]));
            const Eigen::Vector3d b = semi_axes(ws.G[j]);
            worst_ratio = std::max(worst_ratio, b(0) / b(2));
        }
        // Measured 3.0091 (edges and corners): the block never reaches the k_r = 4 clamp.
        INFO("largest axis ratio " << worst_ratio);
        REQUIRE(worst_ratio <= cfg.k_r);
    }
}

TEST_CASE("isolated kernel: semi-axes k_n h m_a along v and k_n h m_b across",
          "[preprocess][kernels]") {
    const PreprocessConfig cfg;
    const uint64_t seed = 7;
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> U(-1, 1);
    double worst_iso = 0.0;
    for (int trial = 0; trial < 200; ++trial) {
        INFO("seed " << seed << " trial " << trial);
        const double h = std::pow(10.0, 3.0 * U(rng));
        Eigen::Vector3d v(U(rng), U(rng), U(rng));
        v *= h * 80.0 * std::abs(U(rng)) / v.norm(); // |v|/h in [0, 80): some beyond v_max
        const double vn = std::min(v.norm() / h, cfg.v_max);
        const double ma = 1 + cfg.stretch * vn / cfg.v_max, mb = 1 / std::sqrt(ma);
        const Eigen::Matrix3d G = detail::isolated_kernel(v, h, cfg);
        REQUIRE(positive_definite(G));
        const Eigen::Matrix3d Gi = G.inverse();
        const Eigen::Vector3d d = v.normalized();
        // G^-1 maps the unit sphere onto the ellipsoid: along v it stretches by k_n h m_a.
        Eigen::Vector3d t = d.cross(Eigen::Vector3d(U(rng), U(rng), U(rng))).normalized();
        worst_iso = std::max({worst_iso,
                              (Gi * d - cfg.k_n * h * ma * d).norm() / (cfg.k_n * h * ma),
                              (Gi * t - cfg.k_n * h * mb * t).norm() / (cfg.k_n * h * mb)});
    }
    INFO("seed " << seed << " worst relative axis error " << worst_iso);
    REQUIRE(worst_iso <= 5e-15); // measured 4.4e-16
    SECTION("v = 0 gives a sphere of radius k_n h") {
        const Eigen::Matrix3d G = detail::isolated_kernel(Eigen::Vector3d::Zero(), 2.0, cfg);
        INFO("v = 0 error " << (G - Eigen::Matrix3d::Identity() / (cfg.k_n * 2.0)).norm());
        REQUIRE((G - Eigen::Matrix3d::Identity() / (cfg.k_n * 2.0)).norm() <= 1e-15); // 0
    }
    SECTION("non-finite or huge v stays finite") {
        const double inf = std::numeric_limits<double>::infinity();
        REQUIRE(positive_definite(detail::isolated_kernel(Eigen::Vector3d(inf, 0, 0), 1.0, cfg)));
        REQUIRE(positive_definite(detail::isolated_kernel(Eigen::Vector3d(NAN, 1, 0), 1.0, cfg)));
        const Eigen::Matrix3d G =
            detail::isolated_kernel(Eigen::Vector3d(1e300, 1e300, 0), 1.0, cfg);
        REQUIRE(positive_definite(G));
        // Clamped at v_max: m_a = 1 + d.
        INFO("clamped axis error " << semi_axes(G)(0) / (cfg.k_n * (1 + cfg.stretch)) - 1);
        REQUIRE(semi_axes(G)(0) == Approx(cfg.k_n * (1 + cfg.stretch)).epsilon(1e-14)); // 0
    }
    SECTION("compute_kernels uses it for N_i < 20") {
        auto ws =
            make_workspace({Eigen::Vector3d(1, 2, 3)}, {0.5}, cfg, {Eigen::Vector3d(0, 10, 0)});
        REQUIRE(ws.isolated(0));
        detail::compute_kernels(ws, constant_scaling(1.0), cfg);
        REQUIRE(ws.degenerate[0] == 0);
        REQUIRE((ws.G[0] - detail::isolated_kernel(ws.v[0], 0.5, cfg)).norm() == 0.0);
    }
}

TEST_CASE("symmetric_eigen: sorted, orthonormal, accurate on degenerate input",
          "[preprocess][kernels]") {
    const uint64_t seed = 11;
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> U(0, 1);
    const std::vector<Eigen::Vector3d> spectra = {
        {1, 0.5, 0.25}, {1, 0, 0}, {1, 1, 0},         {1, 1, 1},      {1, 1 - 1e-9, 1 - 2e-9},
        {1, 1e-10, 0},  {0, 0, 0}, {1e-20, 1e-21, 0}, {1e12, 1, 1e-3}};
    for (auto solver : {EigenSolver::Iterative, EigenSolver::Direct}) {
        // Worst over every spectrum and trial: orthonormality, |det R - 1|, the residual
        // |C R - R S| and the eigenvalues against the spectrum C was built from, relative to |C|.
        double ortho = 0.0, det = 0.0, residual = 0.0, values = 0.0;
        for (const auto& sp : spectra)
            for (int trial = 0; trial < 20; ++trial) {
                INFO("seed " << seed << " solver " << int(solver) << " spectrum " << sp.transpose()
                             << " trial " << trial);
                const Eigen::Matrix3d Q = random_rotation(rng);
                const Eigen::Matrix3d C = Q * sp.asDiagonal() * Q.transpose();
                Eigen::Vector3d s;
                Eigen::Matrix3d R;
                REQUIRE(detail::symmetric_eigen(C, solver, s, R));
                REQUIRE(s(0) >= s(1));
                REQUIRE(s(1) >= s(2));
                REQUIRE(s(2) >= 0.0);
                const double scale = std::max(C.norm(), 1e-300);
                ortho = std::max(ortho, (R.transpose() * R - Eigen::Matrix3d::Identity()).norm());
                det = std::max(det, std::abs(R.determinant() - 1.0));
                residual = std::max(residual, (C * R - R * s.asDiagonal()).norm() / scale);
                values = std::max(values, (s - sp).norm() / scale);
            }
        INFO("seed " << seed << " solver " << int(solver) << ": orthonormality " << ortho
                     << ", |det - 1| " << det << ", residual " << residual << ", eigenvalues "
                     << values);
        // Measured: iterative 1.4e-15, 1.1e-15, 7.2e-16, 8.9e-16; direct (closed form, loses
        // digits on near-degenerate spectra) 7.4e-16, 6.7e-16, 5.5e-9, 5.0e-9.
        const bool direct = solver == EigenSolver::Direct;
        CHECK(ortho <= 1.5e-14);
        CHECK(det <= 1.5e-14);
        CHECK(residual <= (direct ? 5.5e-8 : 1e-14));
        CHECK(values <= (direct ? 5e-8 : 1e-14));
    }
    Eigen::Vector3d s;
    Eigen::Matrix3d R;
    Eigen::Matrix3d bad = Eigen::Matrix3d::Identity();
    bad(1, 2) = bad(2, 1) = NAN;
    REQUIRE_FALSE(detail::symmetric_eigen(bad, EigenSolver::Direct, s, R));
    REQUIRE(s.isZero());
    REQUIRE(R.isIdentity());
}

TEST_CASE("compute_kernels rejects bad workspaces with a clear error", "[preprocess][kernels]") {
    const PreprocessConfig cfg;
    auto ws = make_workspace(lattice_block(3, 3, 3, 0.4), std::vector<double>(27, 1.0), cfg);
    SECTION("h <= 0") {
        ws.h[4] = 0.0;
        REQUIRE_THROWS_WITH(detail::compute_kernels(ws, constant_scaling(1.0), cfg),
                            Catch::Contains("h[4]"));
    }
    SECTION("neighbour index out of range") {
        ws.kind.assign(27, static_cast<int32_t>(Kind::FreeSurface));
        ws.nb_index[0] = 1000;
        REQUIRE_THROWS_WITH(detail::compute_kernels(ws, constant_scaling(1.0), cfg),
                            Catch::Contains("nb_index"));
    }
    SECTION("ks not positive") {
        ws.kind.assign(27, static_cast<int32_t>(Kind::FreeSurface));
        REQUIRE_THROWS_WITH(detail::compute_kernels(ws, constant_scaling(-1.0), cfg),
                            Catch::Contains("ks(h)"));
    }
}
