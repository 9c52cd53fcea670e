// render_tolerance.cpp — the error-bounded mode (RenderConfig::tolerance) against its promise:
// for each tolerance T, on the shared SPlisHSPlasH frame and the generated dam break, auto and
// close view, the settings it picked, its render time beside the default's, and the depth
// error it achieved against the reference renderer (p99 over the pixels both hit, which T
// bounds; median and the pixels hit by only one image beside it).
#include "render_worker.hpp"
#include <CLI/CLI.hpp>

namespace {

nlohmann::json settings_json(const fluidray::IntersectionSettings& s) {
    return {{"step", s.step},
            {"bisection_iterations", s.bisection_iterations},
            {"offset_culling", s.offset_culling},
            {"precise", s.precise}};
}

int run(int argc, char** argv) {
    bench::Session session;
    CLI::App app{"bench_render_tolerance: the error-bounded mode's achieved error and time"};
    std::vector<std::string> scenes{"splishsplash", "dam_break"};
    std::vector<double> tolerances{1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6};
    std::size_t particles = 586000;
    std::string size = "480x270";
    int repeat = 2;
    std::string out = bench::results_path("render_tolerance.json");
    app.add_option("--scenes", scenes)->check(CLI::IsMember({"splishsplash", "dam_break"}));
    app.add_option("--tolerances", tolerances, "tolerances to try, units of h_avg");
    app.add_option("--particles", particles, "dam break size");
    app.add_option("--size", size, "image size WxH");
    app.add_option("--repeat", repeat, "timed renders per point (fastest kept)")
        ->check(CLI::Range(1, 100));
    app.add_option("--out", out, "JSON output file ('' = none)");
    CLI11_PARSE(app, argc, argv);
    const auto [W, H] = bench::parse_size(size);
    const std::map<std::string, double> close_zoom = bench::default_close_zoom();

    auto timed_render = [&](const fluidray::Scene& scene, const fluidray::Camera& cam,
                            const fluidray::RenderConfig& cfg, fluidray::Image& img,
                            fluidray::RenderStats& st) {
        double best = 0;
        for (int r = 0; r < repeat; ++r) {
            const double c0 = bench::process_cpu_s();
            img = fluidray::render(scene, cam, cfg, &st);
            const double cpu = bench::process_cpu_s() - c0;
            best = r == 0 ? cpu : std::min(best, cpu);
        }
        return best;
    };

    nlohmann::json j;
    j["benchmark"] = "render_tolerance";
    j["size"] = size;
    j["repeat"] = repeat;
    j["scenes"] = nlohmann::json::array();
    for (const std::string& sc : scenes) {
        const bench::SceneInput in = bench::scene_input(sc, particles);
        const fluidray::SurfaceModel m = fluidray::preprocess(in.frame(), in.config);
        const fluidray::Scene scene(m);
        nlohmann::json S = {{"scene", sc}, {"particles", m.thick_count() + m.inner_count()},
                            {"h_avg", m.h_avg}, {"views", nlohmann::json::array()}};
        for (const auto& [view, zoom] :
             {std::pair<std::string, double>{"auto", 1.0}, {"close", close_zoom.at(sc)}}) {
            const fluidray::Camera cam = bench::view_camera(m, zoom, W, H);
            fluidray::RenderConfig base;
            base.width = W;
            base.height = H;
            fluidray::RenderConfig rc = base;
            rc.reference = true;
            fluidray::Image ref, def;
            fluidray::RenderStats rs, ds;
            const double ref_cpu = timed_render(scene, cam, rc, ref, rs);
            const double def_cpu = timed_render(scene, cam, base, def, ds);
            const fluidray::DepthError de = fluidray::compare_depth(def, ref, m.h_avg);
            nlohmann::json V = {{"view", view},
                                {"zoom", zoom},
                                {"reference_cpu_s", ref_cpu},
                                {"default", {{"cpu_s", def_cpu},
                                             {"settings", settings_json(ds.settings)},
                                             {"error", bench::error_json(de)}}},
                                {"points", nlohmann::json::array()}};
            for (const double T : tolerances) {
                fluidray::RenderConfig c = base;
                c.tolerance = T;
                fluidray::Image img;
                fluidray::RenderStats st;
                const double cpu = timed_render(scene, cam, c, img, st);
                const fluidray::DepthError e = fluidray::compare_depth(img, ref, m.h_avg);
                V["points"].push_back({{"tolerance", T},
                                       {"cpu_s", cpu},
                                       {"over_default_cpu", bench::ratio(cpu, def_cpu)},
                                       {"settings", settings_json(st.settings)},
                                       {"error", bench::error_json(e)},
                                       {"met", e.p99 <= T}});
                std::cerr << sc << " " << view << " T " << T << ": p99 " << e.p99 << " ("
                          << (e.p99 <= T ? "met" : "NOT met") << "), "
                          << st.settings.bisection_iterations << " bisections"
                          << (st.settings.precise ? ", double" : "") << ", " << cpu
                          << " CPU-s\n";
            }
            S["views"].push_back(V);
        }
        j["scenes"].push_back(S);
    }
    j["machine"] = session.machine();
    return bench::emit(j, out) ? 0 : 1;
}

} // namespace

int main(int argc, char** argv) {
    return bench::guarded("bench_render_tolerance", [&] { return run(argc, argv); });
}
