// Degenerate and extreme frames through preprocess(): every kernel finite and positive
// definite with finite coefficients, or a clear fluidray::Error — never NaN, never a crash.
#include "fluidray/error.hpp"
#include "fluidray/preprocess.hpp"
#include "kernels_fixture.hpp"
#include "skip.hpp"
#include <Eigen/Geometry>
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

using namespace fluidray;
using namespace fluidray::test;

namespace {

struct Frame {
    std::vector<double> pos, h, vel;
    ParticleFrame frame;
    explicit Frame(const std::vector<Eigen::Vector3d>& p, double hh,
                   const std::vector<Eigen::Vector3d>& v = {}) {
        for (const auto& x : p)
            pos.insert(pos.end(), {x.x(), x.y(), x.z()});
        for (const auto& x : v)
            vel.insert(vel.end(), {x.x(), x.y(), x.z()});
        h.assign(p.size(), hh);
        frame.count = p.size();
        frame.position = ArrayView::of(pos.data(), 3);
        frame.smoothing_length = ArrayView::of(h.data(), 1);
        if (!v.empty()) frame.velocity = ArrayView::of(vel.data(), 3);
    }
};

// Every kernel of the model is usable by the renderer.
void require_sound(const SurfaceModel& m) {
    REQUIRE(m.G.size() == m.thick_count());
    REQUIRE(m.coeff.size() == m.thick_count());
    REQUIRE(m.bounds.size() == m.thick_count());
    for (std::size_t i = 0; i < m.thick_count(); ++i) {
        INFO("kernel " << i);
        const Eigen::Matrix3d G = m.G[i].cast<double>();
        REQUIRE(m.centre[i].allFinite());
        REQUIRE(positive_definite(G));
        REQUIRE(std::isfinite(m.coeff[i]));
        REQUIRE(m.coeff[i] > 0.0f);
        REQUIRE(m.coeff[i] <= 1.0f + 1e-6f);
        REQUIRE(m.bounds[i].lo.allFinite());
        REQUIRE(m.bounds[i].hi.allFinite());
        REQUIRE((m.bounds[i].lo.array() < m.bounds[i].hi.array()).all());
    }
}

std::vector<Eigen::Vector3d> offset(std::vector<Eigen::Vector3d> p, const Eigen::Vector3d& o) {
    for (auto& x : p)
        x += o;
    return p;
}

} // namespace

TEST_CASE("stability: empty frame", "[preprocess][stability]") {
    ParticleFrame f;
    f.constant_h = 1.0;
    const SurfaceModel m = preprocess(f);
    REQUIRE(m.thick_count() == 0);
    REQUIRE(m.inner_count() == 0);
}

TEST_CASE("stability: one particle, two coincident, collinear, coplanar",
          "[preprocess][stability]") {
    SECTION("one particle") {
        Frame f({Eigen::Vector3d(1, 2, 3)}, 0.5, {Eigen::Vector3d(5, 0, 0)});
        const SurfaceModel m = preprocess(f.frame);
        REQUIRE(m.thick_count() == 1);
        require_sound(m);
        // Alone: isolated kernel of eq. 10, coefficient 1 (rho = det G).
        REQUIRE(m.coeff[0] == 1.0f); // det G / (det G P(0)), exact
        REQUIRE(m.stats.scaling_fit == ScalingFit::Lattice);
    }
    SECTION("two coincident") {
        Frame f({Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(1, 1, 1)}, 1.0);
        const SurfaceModel m = preprocess(f.frame);
        REQUIRE(m.thick_count() == 2);
        require_sound(m);
    }
    SECTION("collinear") {
        std::vector<Eigen::Vector3d> p;
        for (int k = 0; k < 60; ++k)
            p.emplace_back(0.05 * k, 0.05 * k, 0.0);
        Frame f(p, 1.0);
        const SurfaceModel m = preprocess(f.frame);
        require_sound(m);
        // Enough neighbours (not isolated): anisotropic, stretched along the line, ratio k_r.
        const Eigen::Vector3d a = semi_axes(m.G[30].cast<double>());
        INFO("axis ratio / k_r - 1: " << a(0) / a(2) / PreprocessConfig{}.k_r - 1);
        REQUIRE(a(0) / a(2) == Approx(PreprocessConfig{}.k_r).epsilon(7.5e-7)); // 7.3e-8
    }
    SECTION("coplanar") {
        std::vector<Eigen::Vector3d> p;
        for (int y = 0; y < 20; ++y)
            for (int x = 0; x < 20; ++x)
                p.emplace_back(0.2 * x, 0.3 * y, 0.1 * x);
        Frame f(p, 1.0);
        const SurfaceModel m = preprocess(f.frame);
        REQUIRE(m.thick_count() > 0);
        require_sound(m);
    }
}

TEST_CASE("stability: a tilted one-layer sheet and a tilted line keep kernels of size h",
          "[preprocess][stability]") {
    // bench_stress found these: the interior of a flat or linear frame is classified inner,
    // its covariance's determinant is rounding noise (exactly 0 only when axis-aligned), and
    // k_s = det^(-1/3) came out 2.6e6 (sheet) and 1.1e7 (line): kernels 5e5 h and 3e6 h long,
    // a render that never finished.
    const Eigen::Matrix3d rot =
        Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    std::mt19937 rng(4);
    std::uniform_real_distribution<double> jit(-0.02, 0.02); // +-5 % of the 0.4 spacing
    std::vector<Eigen::Vector3d> sheet, line;
    for (int y = 0; y < 60; ++y)
        for (int x = 0; x < 60; ++x)
            sheet.push_back(rot * Eigen::Vector3d(0.4 * x + jit(rng), 0.4 * y + jit(rng), 0.0));
    for (int k = 0; k < 400; ++k)
        line.push_back(rot * Eigen::Vector3d(0.05 * k, 0.0, 0.0));
    for (const auto* p : {&sheet, &line}) {
        Frame f(*p, 1.0);
        const SurfaceModel m = preprocess(f.frame);
        require_sound(m);
        double longest = 0.0;
        for (std::size_t i = 0; i < m.thick_count(); ++i)
            longest = std::max(longest, semi_axes(m.G[i].cast<double>())(0));
        INFO((p == &sheet ? "sheet" : "line") << ": longest semi-axis " << longest << " h, k_s "
                                              << m.stats.scaling_coeffs[0]);
        CHECK(longest <= (p == &sheet ? 1.5 : 2.0)); // measured 1.30 (sheet), 1.57 (line)
    }
}

TEST_CASE("stability: 10 000 duplicates of one point", "[preprocess][stability]") {
    // Every pair is a neighbour pair (n^2 work): 2.8 s in Release, 152 s under ASan at load ~5;
    // the sanitizer builds take 1000 duplicates, the same degenerate paths at 1/100 the work.
    const std::size_t n = fluidray_test::sanitized_build ? 1000 : 10000;
    Frame f(std::vector<Eigen::Vector3d>(n, Eigen::Vector3d(3, -2, 1)), 1.0);
    const SurfaceModel m = preprocess(f.frame);
    REQUIRE(m.thick_count() + m.inner_count() == n);
    require_sound(m);
    // All coincident: degenerate covariance, isolated kernel; phi at the point is 1.
    REQUIRE(m.stats.degenerate_kernels + m.stats.isolated_particles >= m.thick_count());
    if (m.thick_count() > 0) {
        const Eigen::Vector3d c = m.centre[0].cast<double>();
        INFO("phi - 1 at the point: " << model_field(m, c) - 1);
        REQUIRE(model_field(m, c) == Approx(1.0).epsilon(2.5e-7)); // measured 2.5e-8
    }
}

TEST_CASE("stability: huge offsets and tiny or huge h leave the kernels unchanged",
          "[preprocess][stability]") {
    // Jittered so that no distance ties with r_b or r_cc: rounding at 1e6 must not flip a
    // classification.
    const uint64_t seed = 13;
    INFO("seed " << seed);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> J(-0.01, 0.01);
    auto block = lattice_block(9, 9, 9, 0.4);
    for (auto& x : block)
        x += Eigen::Vector3d(J(rng), J(rng), J(rng));
    Frame ref(block, 1.0);
    const SurfaceModel m0 = preprocess(ref.frame);
    require_sound(m0);
    REQUIRE(m0.inner_count() > 0);
    SECTION("1e6 away from the origin") {
        Frame f(offset(block, Eigen::Vector3d(1e6, -1e6, 1e6)), 1.0);
        const SurfaceModel m = preprocess(f.frame);
        require_sound(m);
        REQUIRE(m.thick_count() == m0.thick_count());
        double worst = 0.0;
        for (std::size_t i = 0; i < m.thick_count(); ++i)
            worst = std::max(worst, double((m.G[i] - m0.G[i]).norm() / m0.G[i].norm()));
        INFO("worst relative G difference " << worst);
        REQUIRE(worst <= 1.3e-6); // measured <= 1.3e-7 here and for the scaled h below
    }
    for (double s : {1e-6, 1e-3, 1e3}) {
        DYNAMIC_SECTION("h scaled by " << s) {
            std::vector<Eigen::Vector3d> p = block;
            for (auto& x : p)
                x *= s;
            Frame f(p, s);
            const SurfaceModel m = preprocess(f.frame);
            require_sound(m);
            REQUIRE(m.thick_count() == m0.thick_count());
            double worst = 0.0;
            for (std::size_t i = 0; i < m.thick_count(); ++i)
                worst = std::max(worst, double((m.G[i] * static_cast<float>(s) - m0.G[i]).norm() /
                                               m0.G[i].norm()));
            INFO("worst relative G difference " << worst);
            REQUIRE(worst <= 1.3e-6);
        }
    }
}

TEST_CASE("stability: constant h and no inner particles pick the documented fits",
          "[preprocess][stability]") {
    SECTION("constant h with inner particles: constant fit") {
        Frame f(lattice_block(10, 10, 10, 0.4), 1.0);
        const SurfaceModel m = preprocess(f.frame);
        require_sound(m);
        REQUIRE(m.inner_count() > 0);
        REQUIRE(m.stats.scaling_fit == ScalingFit::Constant);
        REQUIRE(m.stats.scaling_coeffs.size() == 1);
        INFO("constant k_s relative to the lattice closed form: "
             << m.stats.scaling_coeffs[0] / lattice_ks() - 1);
        REQUIRE(m.stats.scaling_coeffs[0] == Approx(lattice_ks()).epsilon(5e-15)); // 4.4e-16
    }
    SECTION("no inner particles: lattice fit") {
        Frame f(lattice_block(4, 4, 4, 0.4), 1.0);
        const SurfaceModel m = preprocess(f.frame);
        require_sound(m);
        REQUIRE(m.inner_count() == 0);
        REQUIRE(m.stats.scaling_fit == ScalingFit::Lattice);
    }
    SECTION("variable h: polynomial fit, positive over the frame") {
        const uint64_t seed = 21;
        INFO("seed " << seed);
        std::mt19937_64 rng(seed);
        std::uniform_real_distribution<double> U(0.8, 1.3);
        Frame f(lattice_block(14, 14, 14, 0.4), 1.0);
        for (auto& x : f.h)
            x = U(rng);
        const SurfaceModel m = preprocess(f.frame);
        require_sound(m);
        REQUIRE(m.stats.scaling_fit == ScalingFit::Polynomial);
    }
}

TEST_CASE("stability: the pipeline's lattice block has I/h-like kernels and phi above iso",
          "[preprocess][stability]") {
    const int n = 12;
    Frame f(lattice_block(n, n, n, 0.4), 1.0);
    const SurfaceModel m = preprocess(f.frame);
    require_sound(m);
    for (std::size_t i = 0; i < m.thick_count(); ++i) {
        const Eigen::Vector3d a = semi_axes(m.G[i].cast<double>());
        REQUIRE(a(0) / a(2) <= PreprocessConfig{}.k_r * (1 + 1e-5));
        REQUIRE(a(0) <= 1.5); // no kernel larger than its neighbourhood
        // Every thick centre lies inside the surface.
        REQUIRE(model_field(m, m.centre[i].cast<double>()) > m.iso);
    }
}
