// test_render_closed_form.cpp — closed-form checks: one isolated kernel renders as the sphere
// of radius k_n h q* (P(q*) = iso / coeff); an ellipsoidal kernel as the analytic ellipsoid.
#include "fluidray/error.hpp"
#include "fluidray/render.hpp"
#include "test_render_models.hpp"
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

using namespace fluidray;
using namespace fluidray_test;

namespace {

// Ray–ellipsoid {x : |M (x - c)| <= 1}: nearest t >= 0 or +inf; chord length in `chord`.
double ray_ellipsoid(const Vector3d& o, const Vector3d& d, const Vector3d& c,
                     const Eigen::Matrix3d& M, double& chord) {
    const Vector3d a = M * (o - c), b = M * d;
    const double A = b.dot(b), B = a.dot(b), C = a.dot(a) - 1.0;
    const double disc = B * B - A * C;
    chord = 0.0;
    if (disc <= 0) return std::numeric_limits<double>::infinity();
    const double s = std::sqrt(disc);
    chord = 2.0 * s / A;
    const double t0 = (-B - s) / A;
    return t0 >= 0 ? t0 : std::numeric_limits<double>::infinity();
}

struct Check {
    int both = 0, missed_grazing = 0, missed = 0, extra = 0;
    double max_err = 0.0;
};

// Compares the depth image with the analytic surface |M (x - c)| = 1 (world coordinates).
Check check_depth(const Image& img, const Camera& cam, const Vector3d& c_world,
                  const Eigen::Matrix3d& M, double step_world) {
    Check k;
    const Vector3d f = (cam.target - cam.eye).normalized();
    const Vector3d r = f.cross(cam.up).normalized();
    const Vector3d u = r.cross(f);
    const double sy = std::tan(0.5 * cam.fov_deg * M_PI / 180.0);
    const double sx = sy * img.width / img.height;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const Vector3d d = (f + (2.0 * (x + 0.5) / img.width - 1.0) * sx * r +
                                (1.0 - 2.0 * (y + 0.5) / img.height) * sy * u)
                                   .normalized();
            double chord;
            const double t = ray_ellipsoid(cam.eye, d, c_world, M, chord);
            const float got = img.depth[std::size_t(y) * img.width + x];
            if (std::isfinite(t) && std::isfinite(got)) {
                ++k.both;
                k.max_err = std::max(k.max_err, std::abs(double(got) - t));
            } else if (std::isfinite(t)) {
                // Sampling at a fixed step can step over a chord shorter than the step.
                if (chord < 2.0 * step_world)
                    ++k.missed_grazing;
                else
                    ++k.missed;
            } else if (std::isfinite(got)) {
                ++k.extra;
            }
        }
    return k;
}

} // namespace

TEST_CASE("an isolated isotropic kernel renders as the sphere of radius k_n h q*", "[render]") {
    const double h = 0.04, kn = 0.35;
    for (const float coeff : {1.0f, 0.6f}) {
        SurfaceModel m;
        m.origin = Vector3d(1000.0, -20.0, 5.0); // far from the world origin: float precision
        m.h_avg = float(h);
        add_kernel(m, Vector3f(0.01f, 0.02f, -0.01f), Matrix3f::Identity() / float(kn * h), coeff);
        compute_bounds(m);
        const double qs = profile_root(m.iso / coeff);
        const double R = kn * h * qs;
        INFO("coeff " << coeff << " q* " << qs << " R/h " << R / h);
        Scene scene(m);
        const Vector3d c = m.origin + m.centre[0].cast<double>();
        Camera cam;
        cam.eye = c + Vector3d(0.3, 0.2, 1.0).normalized() * (8 * R);
        cam.target = c;
        cam.fov_deg = 20.0;
        RenderConfig cfg;
        cfg.width = 64;
        cfg.height = 48;
        RenderStats st;
        const Image img = render(scene, cam, cfg, &st);
        const Check k = check_depth(img, cam, c, Eigen::Matrix3d::Identity() / R, cfg.step * h);
        INFO("both " << k.both << " grazing misses " << k.missed_grazing << " misses " << k.missed
                     << " extra " << k.extra << " max err/h " << k.max_err / h);
        CHECK(k.both > 500);
        CHECK(k.missed == 0);
        CHECK(k.extra == 0);
        CHECK(k.max_err <= 1.5e-5 * h); // measured 8.6e-7 h (coeff 0.6), 1.4e-6 h (coeff 1)
        CHECK(st.rays == 64u * 48u);
    }
}

TEST_CASE("an ellipsoidal kernel renders as the analytic ellipsoid at the iso level", "[render]") {
    const double h = 0.5;
    const uint32_t seed = 12345;
    INFO("seed " << seed);
    std::mt19937 rng(seed);
    for (int trial = 0; trial < 3; ++trial) {
        SurfaceModel m;
        m.h_avg = float(h);
        const Matrix3f Rm = random_rotation(rng);
        const Vector3f ax(1.6f, 0.7f, 1.0f);
        const Matrix3f G = Rm * ax.cwiseInverse().asDiagonal() * Rm.transpose() / float(h);
        add_kernel(m, Vector3f(0.3f, -0.2f, 0.1f), G, 1.0f);
        compute_bounds(m);
        const double qs = profile_root(m.iso);
        const Eigen::Matrix3d M = G.cast<double>() / qs; // iso surface |G r| = q*
        Scene scene(m);
        const Vector3d c = m.centre[0].cast<double>();
        Camera cam;
        cam.eye = c + Vector3d(1.0, 0.5 - 0.4 * trial, 0.7).normalized() * (8 * h);
        cam.target = c;
        cam.fov_deg = 25.0;
        RenderConfig cfg;
        cfg.width = 80;
        cfg.height = 60;
        const Image img = render(scene, cam, cfg);
        const Check k = check_depth(img, cam, c, M, cfg.step * h);
        INFO("trial " << trial << " both " << k.both << " grazing " << k.missed_grazing
                      << " misses " << k.missed << " extra " << k.extra << " max err/h "
                      << k.max_err / h);
        CHECK(k.both > 500);
        CHECK(k.missed == 0);
        CHECK(k.extra == 0);
        CHECK(k.max_err <= 1e-4 * h); // measured 4.2e-6, 2.8e-5, 3.1e-6 h for the trials
    }
}

TEST_CASE("misses have depth +inf and background colour; bad config is rejected", "[render]") {
    SurfaceModel m;
    m.h_avg = 1.0f;
    add_kernel(m, Vector3f(0, 0, 0), Matrix3f::Identity(), 1.0f);
    compute_bounds(m);
    Scene scene(m);
    Camera cam;
    cam.eye = Vector3d(0, 0, 10);
    cam.target = Vector3d(100, 0, 10); // looking away
    RenderConfig cfg;
    cfg.width = 16;
    cfg.height = 8;
    const Image img = render(scene, cam, cfg);
    for (float d : img.depth)
        CHECK(std::isinf(d));
    CHECK(img.rgba[0] == 255);
    cfg.width = 0;
    CHECK_THROWS_AS(render(scene, cam, cfg), Error);
    cfg.width = 16;
    cfg.step = -1;
    CHECK_THROWS_AS(render(scene, cam, cfg), Error);
    SurfaceModel bad = m;
    bad.coeff.clear();
    CHECK_THROWS_AS(Scene(bad), Error);
    bad = m;
    bad.centre[0].x() = std::numeric_limits<float>::quiet_NaN();
    CHECK_THROWS_AS(Scene(bad), Error);
    bad = m;
    bad.h_avg = 0.0f;
    CHECK_THROWS_AS(Scene(bad), Error);
}

TEST_CASE("compare_depth: known quantiles, mismatches and errors", "[render]") {
    // 1000 pixels both hit with errors k/1000 h (k = 0..999, shuffled), 10 hit by one image
    // only, 10 by neither: median 0.5 (rank round(0.5 * 999) = 500 -> 0.500), p99 0.989
    // (rank round(0.99 * 999) = 989), max 0.999, mismatch 10/1020.
    const uint32_t seed = 77;
    INFO("seed " << seed);
    std::mt19937 rng(seed);
    std::vector<int> k(1000);
    for (int i = 0; i < 1000; ++i)
        k[i] = i;
    std::shuffle(k.begin(), k.end(), rng);
    const double h = 0.25;
    Image a, b;
    a.width = b.width = 1020;
    a.height = b.height = 1;
    const float inf = std::numeric_limits<float>::infinity();
    for (int i = 0; i < 1000; ++i) {
        a.depth.push_back(2.0f);
        b.depth.push_back(float(2.0 + h * k[i] / 1000.0));
    }
    for (int i = 0; i < 10; ++i) {
        a.depth.push_back(i % 2 ? 1.0f : inf);
        b.depth.push_back(i % 2 ? inf : 1.0f);
    }
    for (int i = 0; i < 10; ++i) {
        a.depth.push_back(inf);
        b.depth.push_back(inf);
    }
    const DepthError e = compare_depth(a, b, h);
    const DepthError t = depth_error(a, b, h);
    INFO("median " << e.median << " p99 " << e.p99 << " max " << e.max << " mismatch "
                   << e.mismatch_fraction);
    CHECK(e.both_hit == 1000);
    CHECK(std::abs(e.median - 0.5) <= 1e-6); // float depths: 2 + 0.125 to float rounding
    CHECK(std::abs(e.p99 - 0.989) <= 1e-6);
    CHECK(std::abs(e.max - 0.999) <= 1e-6);
    CHECK(e.mismatch_fraction == 10.0 / 1020.0);
    CHECK(e.median == t.median); // the tests' own quantiles agree exactly
    CHECK(e.p99 == t.p99);
    CHECK(e.max == t.max);
    b.width = 1019;
    CHECK_THROWS_AS(compare_depth(a, b, h), Error);
    b.width = 1020;
    CHECK_THROWS_AS(compare_depth(a, b, 0.0), Error);
}
