// test_render_triangles.cpp — static triangle geometry: seen by primary rays (depth of the
// plane), receives the fluid's shadow, and occludes the fluid in front of it.
#include "fluidray/render.hpp"
#include "test_render_models.hpp"
#include <catch2/catch.hpp>
#include <cmath>

using namespace fluidray;
using namespace fluidray_test;

namespace {

// A horizontal square at height y (world), half size s around (cx, cz).
TriangleMesh quad_y(float y, float cx, float cz, float s) {
    TriangleMesh t;
    t.vertices = {
        {cx - s, y, cz - s}, {cx + s, y, cz - s}, {cx + s, y, cz + s}, {cx - s, y, cz + s}};
    t.indices = {0, 2, 1, 0, 3, 2};
    return t;
}

} // namespace

TEST_CASE("a floor under a kernel: depth of the plane, shadow under the fluid",
          "[render][triangles]") {
    SurfaceModel m;
    m.h_avg = 1.0f;
    m.origin = Vector3d(50, 0, 0);
    add_kernel(m, Vector3f(0, 2, 0), Matrix3f::Identity() / 1.5f, 1.0f);
    compute_bounds(m);
    Scene scene(m, {quad_y(0.0f, 50.0f, 0.0f, 10.0f)});
    Camera cam;
    cam.eye = Vector3d(50, 12, 0.001);
    cam.target = Vector3d(50, 0, 0);
    cam.up = Vector3d(0, 0, -1);
    cam.fov_deg = 60;
    RenderConfig cfg;
    cfg.width = 64;
    cfg.height = 64;
    cfg.mode = RenderMode::Shadows;
    cfg.light_dir =
        Eigen::Vector3f(1, -1, 0); // 45 degrees: the shadow lies 2 (the height) along +x
    const Image img = render(scene, cam, cfg);
    // Corner pixel: the floor, lit; its depth is the distance to the plane y = 0.
    const int corner = 2 * 64 + 2;
    REQUIRE(std::isfinite(img.depth[corner]));
    // Shadowed floor next to the sphere's silhouette vs lit floor in the corner: the fluid is
    // hit in the centre, so look just outside its image radius but inside its shadow.
    const double R = 1.5 * profile_root(m.iso);
    int shadowed = 0, lit = 0;
    double max_y = 0.0; // distance of the floor points from the plane y = 0
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) {
            const std::size_t i = std::size_t(y) * 64 + x;
            const double d = img.depth[i];
            if (!std::isfinite(d) || d < 11.0) continue; // fluid, or no floor
            // World point on the floor.
            const double u = (2.0 * (x + 0.5) / 64 - 1.0), v = (1.0 - 2.0 * (y + 0.5) / 64);
            const double tanh = std::tan(M_PI / 6);
            const Vector3d dir = Vector3d(u * tanh, -1.0, -v * tanh).normalized();
            const Vector3d p = cam.eye + d * dir;
            max_y = std::max(max_y, std::abs(p.y()));
            // The shadow of the sphere: an ellipse around x = 52 with semi-axes R sqrt(2), R.
            const double e = std::hypot((p.x() - 52.0) / (R * std::sqrt(2.0)), p.z() / R);
            const int grey = img.rgba[4 * i + 1];
            if (e < 0.8) {
                CHECK(grey < 100);
                ++shadowed;
            } else if (e > 1.25) {
                CHECK(grey > 120);
                ++lit;
            }
        }
    INFO("shadowed " << shadowed << " lit " << lit << " max |y| of floor points " << max_y);
    CHECK(max_y < 1e-3); // measured 5.7e-4 (the test's ray against the renderer's)
    CHECK(lit > 3000);    // measured 3875
    CHECK(shadowed > 40); // measured 58
}

TEST_CASE("a triangle in front of the fluid hides it", "[render][triangles]") {
    SurfaceModel m;
    m.h_avg = 1.0f;
    add_kernel(m, Vector3f(0, 0, 0), Matrix3f::Identity() / 1.5f, 1.0f);
    compute_bounds(m);
    Scene scene(m, {quad_y(3.0f, 0.0f, 0.0f, 0.5f)});
    Camera cam;
    cam.eye = Vector3d(0, 10, 0.001);
    cam.target = Vector3d(0, 0, 0);
    cam.up = Vector3d(0, 0, -1);
    cam.fov_deg = 30;
    RenderConfig cfg;
    cfg.width = 33;
    cfg.height = 33;
    const Image img = render(scene, cam, cfg);
    const std::size_t centre = 16 * 33 + 16;
    // The quad at y = 3; measured exactly 7.0f, the margin is float rounding at 7.
    CHECK(img.depth[centre] == Approx(7.0).margin(5e-6));
    const std::size_t side = 16 * 33 + 11;                // beside the quad, on the kernel
    CHECK(img.depth[side] > 8.0f);
    CHECK(std::isfinite(img.depth[side]));
}
