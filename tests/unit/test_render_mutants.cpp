// Tests written for mutants of scripts/mutations.txt that the rest of the suite let survive
// (docs/TESTING.md, "Mutation testing"); each names the mutant it kills.
#include "fluidray/render.hpp"
#include "test_render_models.hpp"
#include <catch2/catch.hpp>
#include <cmath>

using namespace fluidray;
using namespace fluidray_test;

// Kills normal-sign (+grad phi): shading turns the normal towards the viewer, so only the
// normal channel shows the sign. On a sphere every visible outward normal n has
// n . (eye - c) > 0, and at the silhouette's centre n points at the eye.
TEST_CASE("the normal channel holds the outward normal -grad phi / |grad phi|", "[render]") {
    const double h = 0.04, kn = 0.35;
    SurfaceModel m;
    m.h_avg = float(h);
    add_kernel(m, Vector3f(0.0f, 0.0f, 0.0f), Matrix3f::Identity() / float(kn * h), 1.0f);
    compute_bounds(m);
    Scene scene(m);
    const Vector3d c = m.origin + m.centre[0].cast<double>();
    Camera cam;
    const Vector3d to_eye = Vector3d(0.3, 0.2, 1.0).normalized();
    cam.eye = c + to_eye * (8 * kn * h);
    cam.target = c;
    cam.fov_deg = 20.0;
    RenderConfig cfg;
    cfg.width = 32;
    cfg.height = 24;
    cfg.normals = true;
    const Image img = render(scene, cam, cfg);
    REQUIRE(img.normal.size() == 3u * 32u * 24u);
    int hits = 0;
    double worst = 1.0;
    for (std::size_t i = 0; i < img.depth.size(); ++i) {
        if (!std::isfinite(img.depth[i])) continue;
        ++hits;
        const Vector3d n(img.normal[3 * i], img.normal[3 * i + 1], img.normal[3 * i + 2]);
        worst = std::min(worst, n.dot(to_eye));
    }
    const std::size_t centre = std::size_t(12) * 32 + 16;
    const Vector3d nc(img.normal[3 * centre], img.normal[3 * centre + 1],
                      img.normal[3 * centre + 2]);
    INFO("hits " << hits << " min n.to_eye " << worst << " centre " << nc.transpose());
    CHECK(hits > 50); // measured 96 of 768 pixels
    // measured: min n . to_eye 0.35 (silhouette), centre 0.9999; the mutant gives < 0
    CHECK(worst > 0.0);
    CHECK(nc.dot(to_eye) > 0.99);
}
