// render_error.cpp — time against error of the default renderer: sampling step x bisection
// iterations x offset culling, each point's render time and median/p99 depth error against the
// reference renderer, on the 586 000-particle dam break at a modest resolution.
#include "render_common.hpp"
#include <CLI/CLI.hpp>

int main(int argc, char** argv) {
    CLI::App app{"bench_render_error: time vs depth error against the reference"};
    std::size_t particles = 586000;
    int width = 320, height = 180, repeat = 3;
    double zoom = 0.5;
    std::string out = bench::results_path("render_error.json");
    app.add_option("--particles", particles, "approximate particle count");
    app.add_option("--width", width);
    app.add_option("--height", height);
    app.add_option("--repeat", repeat, "timed renders per point (the fastest is kept)");
    app.add_option("--zoom", zoom,
                   "eye distance relative to the auto camera (0.5: fluid fills the frame)");
    app.add_option("--out", out, "JSON output file ('' = none)");
    CLI11_PARSE(app, argc, argv);

    double pre = 0;
    const fluidray::SurfaceModel m = bench::cached_dam_break_model(particles, &pre);
    fluidray::Scene scene(m);
    fluidray::Camera cam = bench::auto_camera(m, double(width) / height);
    cam.eye = cam.target + zoom * (cam.eye - cam.target);

    fluidray::RenderConfig base;
    base.width = width;
    base.height = height;
    fluidray::RenderConfig rc = base;
    rc.reference = true;
    fluidray::RenderStats rs;
    const double c0 = bench::process_cpu_s();
    const fluidray::Image ref = fluidray::render(scene, cam, rc, &rs);
    const double ref_cpu = bench::process_cpu_s() - c0;

    nlohmann::json points = nlohmann::json::array();
    for (int culling = 1; culling >= 0; --culling)
        for (double step : {0.05, 0.1, 0.2, 0.4})
            for (int bis : {0, 2, 4, 8}) {
                fluidray::RenderConfig c = base;
                c.step = step;
                c.bisection_iterations = bis;
                c.offset_culling = culling ? 0.5 : 0.0;
                double best_wall = 1e300, best_cpu = 1e300;
                fluidray::Image img;
                fluidray::RenderStats st;
                for (int r = 0; r < repeat; ++r) {
                    const double t0 = bench::process_cpu_s();
                    img = fluidray::render(scene, cam, c, &st);
                    best_cpu = std::min(best_cpu, bench::process_cpu_s() - t0);
                    best_wall = std::min(best_wall, st.render_s);
                }
                const fluidray::DepthError e = fluidray::compare_depth(img, ref, m.h_avg);
                points.push_back({{"step", step},
                                  {"bisection", bis},
                                  {"offset_culling", bool(culling)},
                                  {"render_s", best_wall},
                                  {"render_cpu_s", best_cpu},
                                  {"median", e.median},
                                  {"p99", e.p99},
                                  {"max", e.max},
                                  {"mismatch_fraction", e.mismatch_fraction},
                                  {"kernels_per_ray", st.kernels_per_ray_mean},
                                  {"samples_per_ray", st.samples_per_ray_mean}});
                std::cerr << "step " << step << " bis " << bis << " culling " << culling << " cpu "
                          << best_cpu << " median " << e.median << " p99 " << e.p99 << "\n";
            }
    nlohmann::json j;
    j["benchmark"] = "render_error";
    j["scene"] = "dam_break";
    j["particles"] = m.stats.particles;
    j["thick_particles"] = m.thick_count();
    j["inner_particles"] = m.inner_count();
    j["width"] = width;
    j["height"] = height;
    j["camera"] = "auto camera, eye at " + std::to_string(zoom) + " of its distance";
    j["machine"] = bench::machine();
    j["note"] =
        "time = fastest of `repeat` renders; render_cpu_s is process CPU time (all threads), "
        "more stable than wall time on this shared machine; errors in units of h_avg over "
        "pixels both hit, against the reference (all kernels, step 0.005, 40 bisections, double)";
    j["reference_cpu_s"] = ref_cpu;
    j["reference_s"] = rs.render_s;
    j["points"] = points;
    bench::emit(j, out);
    return 0;
}
