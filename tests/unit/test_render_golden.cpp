// test_render_golden.cpp — golden images of each mode on a small scene (lattice pool, a sheet
// of ellipsoids, droplets, a floor quad). Threshold: mean |diff| <= 2/255 per channel and at most
// 1 % of pixels with a channel off by > 16/255. Regenerate with FLUIDRAY_UPDATE_GOLDEN=1.
#include "fluidray/io.hpp"
#include "fluidray/render.hpp"
#include "test_render_models.hpp"
#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <string>

using namespace fluidray;
using namespace fluidray_test;

namespace {

SurfaceModel golden_scene() {
    const float h = 0.1f;
    SurfaceModel m;
    m.h_avg = h;
    m.origin = Vector3d(10.0, 0.0, -3.0);
    add_lattice_block(m, Vector3f(0, 0, 0), 16, 5, 12, h, 0.7f);
    std::mt19937 rng(99u);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (int i = 0; i < 25; ++i) {
        const Vector3f p(0.2f + 0.3f * u(rng), 0.25f + 0.3f * u(rng), 0.1f + 0.3f * u(rng));
        const Matrix3f R = random_rotation(rng);
        const Matrix3f G =
            R * Vector3f(1 / 1.4f, 1 / 0.8f, 1 / 0.8f).asDiagonal() * R.transpose() / h;
        add_kernel(m, p, G, 1.0f, p.y());
    }
    for (int i = 0; i < 12; ++i)
        add_kernel(m, Vector3f(0.6f * u(rng), 0.45f + 0.2f * u(rng), 0.45f * u(rng)),
                   Matrix3f::Identity() / (0.35f * h), 1.0f, 0.6f);
    brute_force_coefficients(m);
    return m;
}

TriangleMesh floor_quad(const SurfaceModel& m) {
    TriangleMesh t;
    const float y = static_cast<float>(m.origin.y()) - 0.03f;
    const float x0 = float(m.origin.x()) - 0.4f, x1 = float(m.origin.x()) + 1.1f;
    const float z0 = float(m.origin.z()) - 0.4f, z1 = float(m.origin.z()) + 0.9f;
    t.vertices = {{x0, y, z0}, {x1, y, z0}, {x1, y, z1}, {x0, y, z1}};
    t.indices = {0, 2, 1, 0, 3, 2};
    t.colour = Vector3f(0.8f, 0.75f, 0.65f);
    return t;
}

std::string golden_path(const std::string& name) {
    return std::string(FLUIDRAY_TEST_DATA) + "/golden/render_" + name + ".png";
}

void compare_golden(const Image& img, const std::string& name) {
    const std::string path = golden_path(name);
    const char* update = std::getenv("FLUIDRAY_UPDATE_GOLDEN");
    if (update && std::string(update) == "1") {
        std::filesystem::create_directories(std::filesystem::path(path).parent_path());
        write_image(path, img);
        WARN("updated " << path);
        return;
    }
    INFO("golden " << path << " (regenerate with FLUIDRAY_UPDATE_GOLDEN=1)");
    REQUIRE(std::filesystem::exists(path));
    const Image ref = read_image(path);
    REQUIRE(ref.width == img.width);
    REQUIRE(ref.height == img.height);
    double sum = 0;
    std::size_t bad = 0;
    const std::size_t n = std::size_t(img.width) * img.height;
    for (std::size_t i = 0; i < n; ++i) {
        int worst = 0;
        for (int c = 0; c < 3; ++c) {
            const int d = std::abs(int(img.rgba[4 * i + c]) - int(ref.rgba[4 * i + c]));
            sum += d;
            worst = std::max(worst, d);
        }
        if (worst > 16) ++bad;
    }
    const double mean = sum / (3.0 * double(n));
    INFO("mean abs diff " << mean << "/255, pixels > 16/255: " << bad << " of " << n);
    CHECK(mean <= 2.0);
    CHECK(double(bad) <= 0.01 * double(n));
}

} // namespace

TEST_CASE("golden images of every mode", "[render][golden]") {
    const SurfaceModel m = golden_scene();
    Scene scene(m, {floor_quad(m)});
    // A fixed camera: the golden images pin the renderer, not the auto-framing.
    Camera cam;
    cam.target = m.origin + Vector3d(0.32, 0.2, 0.22);
    cam.eye = cam.target + Vector3d(0.75, 0.6, 0.95);
    cam.fov_deg = 40.0;
    struct Case {
        const char* name;
        RenderMode mode;
        bool colour;
    };
    for (const Case& c :
         {Case{"opaque", RenderMode::Opaque, false}, Case{"shadows", RenderMode::Shadows, false},
          Case{"ao", RenderMode::AO, false}, Case{"transparent", RenderMode::Transparent, false},
          Case{"opaque_viridis", RenderMode::Opaque, true},
          Case{"ao_coolwarm", RenderMode::AO, true}}) {
        SECTION(c.name) {
            RenderConfig cfg;
            cfg.width = 96;
            cfg.height = 64;
            cfg.mode = c.mode;
            cfg.colour_map = c.colour;
            cfg.colormap = std::string(c.name).find("coolwarm") != std::string::npos
                               ? Colormap::Coolwarm
                               : Colormap::Viridis;
            compare_golden(render(scene, cam, cfg), c.name);
        }
    }
}
