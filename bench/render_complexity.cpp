// render_complexity.cpp — image-space complexity: the same dam break refined from 100 k
// particles upwards, rendered opaque and transparent (interleaved) at a fixed 960x540
// auto-framed view (paper §6, Fig. 5b/d).
#include "render_common.hpp"
#include <CLI/CLI.hpp>
#include <optional>

namespace {
int run(int argc, char** argv) {
    bench::Session session;
    CLI::App app{"bench_render_complexity: render time against particle count at a fixed image"};
    std::vector<std::size_t> counts{100000, 250000, 586000, 1000000, 2000000};
    int width = 960, height = 540, repeat = 3;
    std::string out = bench::results_path("render_complexity.json");
    app.add_option("--particles", counts, "particle counts");
    app.add_option("--width", width)->check(CLI::Range(1, 16384));
    app.add_option("--height", height)->check(CLI::Range(1, 16384));
    app.add_option("--repeat", repeat, "timed renders per count and mode (fastest kept)")
        ->check(CLI::Range(1, 1000));
    app.add_option("--out", out, "JSON output file ('' = none)");
    CLI11_PARSE(app, argc, argv);

    const fluidray::RenderMode modes[2] = {fluidray::RenderMode::Opaque,
                                           fluidray::RenderMode::Transparent};
    nlohmann::json points = nlohmann::json::array();
    for (std::size_t n : counts) {
        nlohmann::json build;
        const fluidray::SurfaceModel m = bench::dam_break_model(n, &build);
        std::optional<fluidray::Scene> scene;
        const bench::Sample scene_t = bench::timed([&] { scene.emplace(m); });
        const fluidray::Camera cam = bench::auto_camera(m, double(width) / height);
        fluidray::RenderConfig cfg[2];
        fluidray::RenderStats st[2];
        std::vector<std::function<bench::Sample()>> variants;
        for (int k = 0; k < 2; ++k) {
            cfg[k].width = width;
            cfg[k].height = height;
            cfg[k].mode = modes[k];
            variants.push_back([&, k] {
                const double c0 = bench::process_cpu_s();
                fluidray::render(*scene, cam, cfg[k], &st[k]);
                return bench::Sample{st[k].render_s, bench::process_cpu_s() - c0};
            });
        }
        const std::vector<bench::Series> t = bench::interleaved(repeat, variants);
        nlohmann::json per_mode = nlohmann::json::object();
        for (int k = 0; k < 2; ++k)
            per_mode[fluidray::mode_name(modes[k])] = {
                {"render_s", t[k].best_wall()},
                {"render_cpu_s", t[k].best_cpu()},
                {"est_idle_2core_s", t[k].best_cpu() / 2},
                {"runs", t[k].runs_json()},
                {"kernels_per_ray", st[k].kernels_per_ray_mean},
                {"samples_per_ray", st[k].samples_per_ray_mean},
                {"full_pass_rays", st[k].full_pass_rays}};
        std::cerr << n << " cpu opaque " << t[0].best_cpu() << " transparent " << t[1].best_cpu()
                  << "\n";
        points.push_back(
            {{"particles", m.stats.particles},
             {"thick_particles", m.thick_count()},
             {"inner_particles", m.inner_count()},
             {"preprocess_s", build["preprocess_s"]},
             {"model_build", build},
             {"scene_build_s", scene_t.wall},
             {"scene_build_cpu_s", scene_t.cpu},
             {"modes", per_mode},
             {"cpu_ratio_transparent_over_opaque",
              bench::ratio(t[1].best_cpu(), t[0].best_cpu())}});
    }
    nlohmann::json j;
    j["benchmark"] = "render_complexity";
    j["scene"] = "dam_break (generate_dam_break, seed 1) at increasing resolution, auto camera";
    j["width"] = width;
    j["height"] = height;
    j["repeat"] = repeat;
    j["note"] = "each count: model generated and preprocessed in this run (preprocess_s: wall); "
                "opaque and transparent rendered interleaved, fastest of `repeat` kept; "
                "render_cpu_s is process CPU time, est_idle_2core_s = cpu/2";
    j["points"] = points;
    j["machine"] = session.machine();
    return bench::emit(j, out) ? 0 : 1;
}
} // namespace

int main(int argc, char** argv) {
    return bench::guarded("bench_render_complexity", [&] { return run(argc, argv); });
}
