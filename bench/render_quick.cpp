// render_quick.cpp — one render of the dam break for profiling (not part of the bench suite's
// figures): --particles, --mode, --width, --height, --repeat, --no-culling, --out-png.
#include "fluidray/io.hpp"
#include "render_common.hpp"
#include <CLI/CLI.hpp>

namespace {
int run(int argc, char** argv) {
    CLI::App app{"bench_render_quick"};
    std::size_t particles = 586000;
    int width = 960, height = 540, repeat = 3, mode = 0;
    bool no_culling = false, reference = false;
    std::string png;
    double zoom = 1.0;
    app.add_option("--zoom", zoom, "eye distance factor (< 1: closer); < 0: look away");
    app.add_option("--particles", particles);
    app.add_option("--width", width);
    app.add_option("--height", height);
    app.add_option("--repeat", repeat);
    app.add_option("--mode", mode, "0 opaque, 1 shadows, 2 AO, 3 transparent")
        ->check(CLI::Range(0, 3));
    app.add_flag("--no-culling", no_culling);
    app.add_flag("--reference", reference);
    app.add_option("--out-png", png);
    CLI11_PARSE(app, argc, argv);
    bench::Session session;
    nlohmann::json build;
    const fluidray::SurfaceModel m = bench::dam_break_model(particles, &build);
    const double t1 = bench::wall_s();
    fluidray::Scene scene(m);
    const double scene_s = bench::wall_s() - t1;
    fluidray::RenderConfig cfg;
    cfg.width = width;
    cfg.height = height;
    cfg.mode = fluidray::RenderMode(mode);
    cfg.reference = reference;
    if (no_culling) cfg.offset_culling = 0;
    fluidray::Camera cam = bench::auto_camera(m, double(width) / height);
    if (zoom < 0)
        cam.target = cam.eye + (cam.eye - cam.target);
    else
        cam.eye = cam.target + zoom * (cam.eye - cam.target);
    nlohmann::json runs = nlohmann::json::array();
    fluidray::Image img;
    fluidray::RenderStats st;
    nlohmann::json cpu = nlohmann::json::array();
    for (int r = 0; r < repeat; ++r) {
        const double c0 = bench::process_cpu_s();
        img = fluidray::render(scene, cam, cfg, &st);
        cpu.push_back(bench::process_cpu_s() - c0);
        runs.push_back(st.render_s);
    }
    nlohmann::json j = {{"thick", m.thick_count()},
                        {"inner", m.inner_count()},
                        {"model_build", build},
                        {"scene_build_s", scene_s},
                        {"render_s", runs},
                        {"render_cpu_s", cpu},
                        {"kernels_per_ray", st.kernels_per_ray_mean},
                        {"samples_per_ray", st.samples_per_ray_mean},
                        {"full_pass_rays", st.full_pass_rays},
                        {"rays", st.rays},
                        {"secondary_rays", st.secondary_rays},
                        {"machine", session.machine()}};
    bench::emit(j, "");
    if (!png.empty()) fluidray::write_image(png, img);
    return 0;
}
} // namespace

int main(int argc, char** argv) {
    return bench::guarded("bench_render_quick", [&] { return run(argc, argv); });
}
