// test_render_transparent.cpp — the transparent continuation finds the exit of a slab: a
// flattened ellipsoidal kernel (exact chord) and a lattice slab with inner spheres (mirror
// symmetry of entry and exit about the mid-plane).
#include "fluidray/render.hpp"
#include "render/intersect.hpp"
#include "test_render_models.hpp"
#include <catch2/catch.hpp>
#include <cmath>

using namespace fluidray;
using namespace fluidray_test;

TEST_CASE("transparent rays leave a flattened kernel at the analytic thickness",
          "[render][transparent]") {
    const double h = 0.2;
    SurfaceModel m;
    m.h_avg = float(h);
    const Vector3f ax(30.0f, 30.0f, 1.5f); // a slab: semi-axes q* a h
    const Matrix3f G = ax.cwiseInverse().asDiagonal() * (1.0f / float(h));
    add_kernel(m, Vector3f(0, 0, 0), G, 1.0f);
    compute_bounds(m);
    Scene scene(m);
    const double qs = profile_root(m.iso);
    detail::IntersectParams p;
    p.step = 0.1 * h;
    p.iso = m.iso;
    for (double angle : {0.0, 20.0, 45.0}) {
        const double a = angle * M_PI / 180.0;
        const Vector3d dir(std::sin(a), 0.0, -std::cos(a));
        const Vector3d org = Vector3d(0.1, 0.05, 0) - 5.0 * dir;
        double entry = 0, exit = 0;
        REQUIRE(detail::transparent_entry_exit(scene, org, dir, p, entry, exit));
        // Exact chord of the ellipsoid |M (x)| = 1, M = G / q*.
        const Eigen::Matrix3d M = G.cast<double>() / qs;
        const Vector3d o = M * org, b = M * dir;
        const double A = b.dot(b), B = o.dot(b), C = o.dot(o) - 1;
        const double s = std::sqrt(B * B - A * C);
        const double t0 = (-B - s) / A, t1 = (-B + s) / A;
        INFO("angle " << angle << " entry " << entry << " vs " << t0 << " exit " << exit << " vs "
                      << t1 << ": errors/h " << std::abs(entry - t0) / h << ", "
                      << std::abs(exit - t1) / h << ", thickness "
                      << std::abs((exit - entry) - (t1 - t0)) / h);
        // Measured over the three angles: entry <= 7.4e-7 h, exit <= 2.6e-6 h, thickness
        // <= 3.3e-6 h.
        CHECK(std::abs(entry - t0) <= 7.5e-6 * h);
        CHECK(std::abs(exit - t1) <= 2.5e-5 * h);
        CHECK(std::abs((exit - entry) - (t1 - t0)) <= 3.5e-5 * h);
    }
}

TEST_CASE("transparent rays cross a lattice slab with inner spheres symmetrically",
          "[render][transparent]") {
    const float h = 0.1f;
    SurfaceModel m;
    m.h_avg = h;
    const int nz = 10; // thick layers on both faces, inner spheres between
    add_lattice_block(m, Vector3f(0, 0, 0), 24, 24, nz, h, 0.7f);
    brute_force_coefficients(m);
    REQUIRE(m.inner_count() > 0);
    Scene scene(m);
    const double mid = 0.5 * 0.4 * h * (nz - 1);
    const double cx = 0.4 * h * 11.5;
    for (bool skipping : {true, false}) {
        detail::IntersectParams p;
        p.step = 0.1 * h;
        p.iso = m.iso;
        p.interval_skipping = skipping;
        const Vector3d dir(0, 0, -1);
        const Vector3d org(cx + 0.013, cx - 0.007, 1.0);
        double entry = 0, exit = 0;
        REQUIRE(detail::transparent_entry_exit(scene, org, dir, p, entry, exit));
        const double z_in = org.z() - entry, z_out = org.z() - exit;
        INFO("skipping " << skipping << " z_in " << z_in << " z_out " << z_out << " mid " << mid
                         << " asymmetry/h " << std::abs((z_in + z_out) / 2 - mid) / h);
        CHECK(z_in > 0.4 * h * (nz - 1)); // outside the top layer
        if (skipping) {
            CHECK(z_out < 0.0); // below the bottom layer
            CHECK(std::abs((z_in + z_out) / 2 - mid) <= 6.5e-6 * h); // measured 6.4e-7 h
        } else {
            // Inner particles carry no kernel: without their intervals the field inside the
            // slab drops below iso and the ray "leaves" at the inner edge of the thick layer.
            // The spheres are what makes the interior inside (paper §4.3).
            CHECK(z_out > 0.0);
        }
    }
}
