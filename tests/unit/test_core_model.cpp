// The kernel profile and the brute-force field of include/fluidray/model.hpp against closed
// forms: exact values of P, its derivative, its integrals, the iso radius, and the field of
// random kernels against the oracle sum and its known integral.
#include "fluidray/model.hpp"
#include "oracles.hpp"
#include <Eigen/Geometry>
#include <catch2/catch.hpp>
#include <cmath>
#include <iomanip>
#include <random>

using namespace fluidray;

TEST_CASE("kernel_profile is 1 - (6x^5 - 15x^4 + 10x^3) on [0, 1] and 0 beyond", "[core][model]") {
    // Values exact in binary: P(1/2) = 1/2, P(1/4) = 1 - 53/512, P(3/4) = 53/512 (P(1 - x) =
    // 1 - P(x)), the ends and outside.
    CHECK(kernel_profile(0.0) == 1.0);
    CHECK(kernel_profile(0.5) == 0.5);
    CHECK(kernel_profile(0.25) == 0.896484375);
    CHECK(kernel_profile(0.75) == 0.103515625);
    CHECK(kernel_profile(1.0) == 0.0);
    CHECK(kernel_profile(1.5) == 0.0);
    CHECK(kernel_profile(1e300) == 0.0);
    CHECK(kernel_profile(-0.25) == 1.0); // |G r| is never negative; clamped
    double worst = 0.0, worst_d = 0.0;
    for (int k = 0; k <= 10000; ++k) {
        const double x = k / 10000.0;
        worst = std::max(worst, std::abs(kernel_profile(x) - oracle::P(x)));
        // P'(x) = -30 x^2 (x - 1)^2.
        const double d = -30.0 * x * x * (x - 1.0) * (x - 1.0);
        worst_d = std::max(worst_d, std::abs(kernel_profile_derivative(x) - d));
    }
    INFO(std::setprecision(3) << "max |P - oracle| " << worst << ", max |P' - closed form| "
                              << worst_d);
    CHECK(worst <= 5e-14);   // measured 4.4e-15 (pow() against Horner)
    CHECK(worst_d <= 1e-14); // measured 6.7e-16
}

TEST_CASE("kernel_profile integrates to 1/2 on [0, 1] and to 5 pi / 21 over the unit ball",
          "[core][model]") {
    // Composite Simpson on [0, 1], 2000 intervals.
    const int n = 2000;
    double line = 0.0, ball = 0.0;
    for (int k = 0; k <= n; ++k) {
        const double x = double(k) / n;
        const double w = (k == 0 || k == n) ? 1.0 : (k % 2 ? 4.0 : 2.0);
        line += w * kernel_profile(x);
        ball += w * 4.0 * M_PI * x * x * kernel_profile(x);
    }
    line /= 3.0 * n;
    ball /= 3.0 * n;
    INFO(std::setprecision(17) << "integral on [0, 1] " << line << ", over the ball " << ball);
    CHECK(std::abs(line - 0.5) <= 1e-14);               // measured 7.8e-16
    CHECK(std::abs(ball - 5.0 * M_PI / 21.0) <= 3e-12); // measured 2.6e-13
}

TEST_CASE("the iso radius of an isotropic kernel solves P(r/a) = iso/coefficient",
          "[core][model]") {
    CHECK(oracle::iso_root(0.5) == 0.5); // closed form: P(1/2) = 1/2
    for (const double level : {0.2, 0.2 / 0.6, 0.05, 0.95}) {
        const double q = oracle::iso_root(level);
        INFO(std::setprecision(17) << "level " << level << " q* " << q << " |P(q*) - level| "
             << std::abs(kernel_profile(q) - level));
        CHECK(q > 0.0);
        CHECK(q < 1.0);
        CHECK(std::abs(kernel_profile(q) - level) <= 1e-14); // measured <= 1.1e-15
    }
    // The paper's iso 0.2 with coefficient 1: P(q*) = 0.2 at q* = 0.673402 (pinned).
    CHECK(std::abs(oracle::iso_root(0.2) - 0.673402) <= 1e-6);
}

TEST_CASE("field_brute_force equals the oracle sum and integrates to c 5 pi / (21 det G)",
          "[core][model]") {
    const uint32_t seed = 4242;
    INFO("seed " << seed);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::normal_distribution<float> nd(0.0f, 1.0f);
    auto rotation = [&] {
        Eigen::Quaternionf q(nd(rng), nd(rng), nd(rng), nd(rng));
        q.normalize();
        return Eigen::Matrix3f(q.toRotationMatrix());
    };
    SurfaceModel m;
    for (int i = 0; i < 60; ++i) {
        const Eigen::Matrix3f R = rotation();
        const Eigen::Vector3f ax(0.3f + u(rng), 0.3f + u(rng), 0.3f + u(rng));
        m.centre.push_back(Eigen::Vector3f(2 * u(rng), 2 * u(rng), 2 * u(rng)));
        m.G.push_back(R * ax.cwiseInverse().asDiagonal() * R.transpose());
        m.coeff.push_back(0.1f + 0.9f * u(rng));
    }
    double worst = 0.0;
    for (int k = 0; k < 2000; ++k) {
        const Eigen::Vector3d x(-0.5 + 3 * u(rng), -0.5 + 3 * u(rng), -0.5 + 3 * u(rng));
        const double want = oracle::field(m.centre, m.G, m.coeff, m.centre.size(), x);
        worst = std::max(worst, std::abs(field_brute_force(m, x) - want) / std::max(want, 1.0));
    }
    INFO(std::setprecision(3) << "max relative difference from the oracle " << worst);
    CHECK(worst <= 6e-14); // measured 5.9e-15

    // One kernel: midpoint quadrature of the field over its bounding box.
    SurfaceModel one;
    one.centre = {m.centre[0]};
    one.G = {m.G[0]};
    one.coeff = {m.coeff[0]};
    const Eigen::Matrix3d Gi = m.G[0].cast<double>().inverse();
    Eigen::Vector3d half;
    for (int k = 0; k < 3; ++k)
        half(k) = Gi.row(k).norm(); // half extent of the support along axis k
    const int n = 64;
    double sum = 0.0;
    for (int a = 0; a < n; ++a)
        for (int b = 0; b < n; ++b)
            for (int c = 0; c < n; ++c) {
                const Eigen::Vector3d t((a + 0.5) / n, (b + 0.5) / n, (c + 0.5) / n);
                const Eigen::Vector3d x = m.centre[0].cast<double>() +
                                          (2.0 * t - Eigen::Vector3d::Ones()).cwiseProduct(half);
                sum += field_brute_force(one, x);
            }
    const double integral = sum * 8.0 * half.prod() / (double(n) * n * n);
    const double want = m.coeff[0] * 5.0 * M_PI / (21.0 * m.G[0].cast<double>().determinant());
    INFO(std::setprecision(10) << "integral " << integral << " closed form " << want);
    CHECK(std::abs(integral / want - 1.0) <= 1e-8); // measured 1.2e-9
}
