// render_error.cpp — time against error of the default renderer: sampling step x bisection
// iterations x offset culling, each point's render time and median/p99 depth error against the
// reference renderer, on the 586 000-particle dam break at a modest resolution. Culling on and
// off are timed interleaved (on, off, on, off, ...) and their CPU ratio is reported per point.
#include "render_common.hpp"
#include <CLI/CLI.hpp>

namespace {
int run(int argc, char** argv) {
    bench::Session session;
    CLI::App app{"bench_render_error: time vs depth error against the reference"};
    std::size_t particles = 586000;
    int width = 320, height = 180, repeat = 3;
    double zoom = 0.5;
    std::string out = bench::results_path("render_error.json");
    app.add_option("--particles", particles, "approximate particle count");
    app.add_option("--width", width)->check(CLI::Range(1, 16384));
    app.add_option("--height", height)->check(CLI::Range(1, 16384));
    app.add_option("--repeat", repeat, "timed renders per point and culling setting (fastest kept)")
        ->check(CLI::Range(1, 1000));
    app.add_option("--zoom", zoom,
                   "eye distance relative to the auto camera (0.5: fluid fills the frame)");
    app.add_option("--out", out, "JSON output file ('' = none)");
    CLI11_PARSE(app, argc, argv);

    nlohmann::json build;
    const fluidray::SurfaceModel m = bench::dam_break_model(particles, &build);
    fluidray::Scene scene(m);
    fluidray::Camera cam = bench::auto_camera(m, double(width) / height);
    cam.eye = cam.target + zoom * (cam.eye - cam.target);

    fluidray::RenderConfig base;
    base.width = width;
    base.height = height;
    fluidray::RenderConfig rc = base;
    rc.reference = true;
    fluidray::RenderStats rs;
    fluidray::Image ref;
    const bench::Sample ref_t = bench::timed([&] { ref = fluidray::render(scene, cam, rc, &rs); });

    nlohmann::json points = nlohmann::json::array(), pairs = nlohmann::json::array();
    for (double step : {0.05, 0.1, 0.2, 0.4})
        for (int bis : {0, 2, 4, 8}) {
            fluidray::RenderConfig c[2] = {base, base}; // [0] culling on, [1] off
            fluidray::Image img[2];
            fluidray::RenderStats st[2];
            std::vector<std::function<bench::Sample()>> variants;
            for (int k = 0; k < 2; ++k) {
                c[k].step = step;
                c[k].bisection_iterations = bis;
                c[k].offset_culling = k == 0 ? 0.5 : 0.0;
                variants.push_back([&, k] {
                    const double c0 = bench::process_cpu_s();
                    img[k] = fluidray::render(scene, cam, c[k], &st[k]);
                    return bench::Sample{st[k].render_s, bench::process_cpu_s() - c0};
                });
            }
            const std::vector<bench::Series> t = bench::interleaved(repeat, variants);
            for (int k = 0; k < 2; ++k) {
                const fluidray::DepthError e = fluidray::compare_depth(img[k], ref, m.h_avg);
                points.push_back({{"step", step},
                                  {"bisection", bis},
                                  {"offset_culling", k == 0},
                                  {"render_s", t[k].best_wall()},
                                  {"render_cpu_s", t[k].best_cpu()},
                                  {"runs", t[k].runs_json()},
                                  {"median", e.median},
                                  {"p99", e.p99},
                                  {"max", e.max},
                                  {"mismatch_fraction", e.mismatch_fraction},
                                  {"kernels_per_ray", st[k].kernels_per_ray_mean},
                                  {"samples_per_ray", st[k].samples_per_ray_mean}});
            }
            pairs.push_back(
                {{"step", step},
                 {"bisection", bis},
                 {"cpu_ratio_off_over_on", bench::ratio(t[1].best_cpu(), t[0].best_cpu())},
                 {"wall_ratio_off_over_on", bench::ratio(t[1].best_wall(), t[0].best_wall())}});
            std::cerr << "step " << step << " bis " << bis << " cpu on " << t[0].best_cpu()
                      << " off " << t[1].best_cpu() << "\n";
        }
    nlohmann::json j;
    j["benchmark"] = "render_error";
    j["scene"] = "dam_break";
    j["particles"] = m.stats.particles;
    j["thick_particles"] = m.thick_count();
    j["inner_particles"] = m.inner_count();
    j["model_build"] = build;
    j["width"] = width;
    j["height"] = height;
    j["zoom"] = zoom;
    j["repeat"] = repeat;
    j["coverage"] = bench::coverage(ref);
    j["note"] = "time = fastest of `repeat` renders, culling on and off interleaved; "
                "render_cpu_s is process CPU time (all threads), more stable than wall time on a "
                "shared machine; errors in units of h_avg over pixels both hit, against the "
                "reference (all kernels, step 0.005, 40 bisections, double)";
    j["reference_cpu_s"] = ref_t.cpu;
    j["reference_s"] = rs.render_s;
    j["points"] = points;
    j["culling_pairs"] = pairs;
    j["machine"] = session.machine();
    return bench::emit(j, out) ? 0 : 1;
}
} // namespace

int main(int argc, char** argv) {
    return bench::guarded("bench_render_error", [&] { return run(argc, argv); });
}
