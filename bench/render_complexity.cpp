// render_complexity.cpp — image-space complexity: the same dam break refined from 100 k
// particles upwards, rendered opaque at a fixed 960x540 auto-framed view (paper §6, Fig. 5b/d).
#include "render_common.hpp"
#include <CLI/CLI.hpp>

int main(int argc, char** argv) {
    CLI::App app{"bench_render_complexity: render time against particle count at a fixed image"};
    std::vector<std::size_t> counts{100000, 250000, 586000, 1000000, 2000000};
    int width = 960, height = 540, repeat = 3;
    std::string out = bench::results_path("render_complexity.json");
    app.add_option("--particles", counts, "particle counts");
    app.add_option("--width", width);
    app.add_option("--height", height);
    app.add_option("--repeat", repeat, "timed renders per count (fastest kept)");
    app.add_option("--out", out, "JSON output file ('' = none)");
    CLI11_PARSE(app, argc, argv);

    nlohmann::json points = nlohmann::json::array();
    for (std::size_t n : counts) {
        double pre = 0;
        const fluidray::SurfaceModel m = bench::cached_dam_break_model(n, &pre);
        const auto tb = std::chrono::steady_clock::now();
        fluidray::Scene scene(m);
        const double build = bench::seconds_since(tb);
        const fluidray::Camera cam = bench::auto_camera(m, double(width) / height);
        nlohmann::json modes = nlohmann::json::object();
        for (auto mode : {fluidray::RenderMode::Opaque, fluidray::RenderMode::Transparent}) {
            fluidray::RenderConfig cfg;
            cfg.width = width;
            cfg.height = height;
            cfg.mode = mode;
            double best_wall = 1e300, best_cpu = 1e300;
            fluidray::RenderStats st;
            for (int r = 0; r < repeat; ++r) {
                const double c0 = bench::process_cpu_s();
                fluidray::render(scene, cam, cfg, &st);
                best_cpu = std::min(best_cpu, bench::process_cpu_s() - c0);
                best_wall = std::min(best_wall, st.render_s);
            }
            modes[mode == fluidray::RenderMode::Opaque ? "opaque" : "transparent"] = {
                {"render_s", best_wall},
                {"render_cpu_s", best_cpu},
                {"est_idle_2core_s", best_cpu / 2},
                {"kernels_per_ray", st.kernels_per_ray_mean},
                {"samples_per_ray", st.samples_per_ray_mean},
                {"full_pass_rays", st.full_pass_rays}};
            std::cerr << n << " " << int(mode) << " cpu " << best_cpu << "\n";
        }
        points.push_back({{"particles", m.stats.particles},
                          {"thick_particles", m.thick_count()},
                          {"inner_particles", m.inner_count()},
                          {"preprocess_s", pre},
                          {"scene_build_s", build},
                          {"modes", modes}});
    }
    nlohmann::json j;
    j["benchmark"] = "render_complexity";
    j["scene"] = "dam_break (generate_dam_break, seed 1) at increasing resolution, auto camera";
    j["width"] = width;
    j["height"] = height;
    j["machine"] = bench::machine();
    j["note"] = "5 M particles not run: preprocessing it does not fit the benchmark budget on this "
                "shared 2-core machine (preprocess of 2 M already takes tens of seconds); "
                "render_cpu_s is process CPU time, est_idle_2core_s = cpu/2";
    j["points"] = points;
    bench::emit(j, out);
    return 0;
}
