// render_scale.cpp — the 586 000-particle dam break at 960x540 and 3840x2160 in every mode,
// beside the paper's desktop figures; kernels per ray with and without offset culling and the
// Figure-4-style heat map of kernels gathered per primary ray. The modes of one view and
// resolution are timed interleaved (A B C D A B C D ...), culling on and off likewise, so that
// their ratios are measured under the same machine load.
#include "fluidray/io.hpp"
#include "render/colormap.hpp"
#include "render_common.hpp"
#include <CLI/CLI.hpp>
#include <algorithm>
#include <map>
#include <optional>

namespace {

struct Timing {
    double wall = 0, cpu = 0, fraction = 1;
    fluidray::RenderStats st;
};

// Renders `strips` evenly spaced horizontal bands covering `fraction` of the rows (all rows
// when fraction >= 1) and extrapolates the time to the whole image: sort-first style sampling
// of the image, so every part of the view is represented.
Timing render_timed(const fluidray::Scene& scene, const fluidray::Camera& cam,
             const fluidray::RenderConfig& cfg, double fraction, fluidray::Image* keep = nullptr) {
    Timing t;
    if (fraction >= 1.0) {
        const double c0 = bench::process_cpu_s();
        fluidray::Image img = fluidray::render(scene, cam, cfg, &t.st);
        t.cpu = bench::process_cpu_s() - c0;
        t.wall = t.st.render_s;
        if (keep) *keep = std::move(img);
        return t;
    }
    // The fixed cost of one render() call (allocating and clearing the full-size image) is
    // measured on an empty region and counted once, not once per band.
    double base_cpu = 0, base_wall = 0;
    {
        const fluidray::PixelRegion empty{0, 0, 0, 0};
        fluidray::RenderStats st;
        const double c0 = bench::process_cpu_s();
        fluidray::render(scene, cam, cfg, &st, &empty);
        base_cpu = bench::process_cpu_s() - c0;
        base_wall = st.render_s;
    }
    const int strips = 16;
    const int band = std::max(1, int(cfg.height * fraction / strips));
    int rows = 0;
    for (int s = 0; s < strips; ++s) {
        const int y0 = int((s + 0.5) * cfg.height / strips) - band / 2;
        const fluidray::PixelRegion r{0, std::max(0, y0), cfg.width,
                                      std::min(cfg.height, y0 + band)};
        fluidray::RenderStats st;
        const double c0 = bench::process_cpu_s();
        fluidray::render(scene, cam, cfg, &st, &r);
        t.cpu += std::max(0.0, bench::process_cpu_s() - c0 - base_cpu);
        t.wall += std::max(0.0, st.render_s - base_wall);
        t.st.rays += st.rays;
        t.st.kernels_gathered += st.kernels_gathered;
        t.st.secondary_rays += st.secondary_rays;
        rows += r.y1 - r.y0;
    }
    t.fraction = double(rows) / cfg.height;
    t.wall = t.wall / t.fraction + base_wall;
    t.cpu = t.cpu / t.fraction + base_cpu;
    t.st.kernels_per_ray_mean = t.st.rays ? double(t.st.kernels_gathered) / t.st.rays : 0;
    return t;
}

const char* paper_mode_name(fluidray::RenderMode m) {
    switch (m) {
    case fluidray::RenderMode::Opaque:
        return "opaque";
    case fluidray::RenderMode::Shadows:
        return "shadows";
    case fluidray::RenderMode::AO:
        return "ao_shadows";
    case fluidray::RenderMode::Transparent:
        return "transparent";
    }
    return "?";
}

// Blue (0) to red (>= 200 kernels), as the paper's Figure 4.
fluidray::Image heat_map(const fluidray::Image& a, const fluidray::Image& b) {
    fluidray::Image out;
    out.width = a.width + b.width;
    out.height = a.height;
    out.rgba.resize(4 * std::size_t(out.width) * out.height);
    for (int y = 0; y < out.height; ++y)
        for (int x = 0; x < out.width; ++x) {
            const fluidray::Image& src = x < a.width ? a : b;
            const int sx = x < a.width ? x : x - a.width;
            const float k = src.kernel_count[std::size_t(y) * src.width + sx];
            const Eigen::Vector3f c =
                fluidray::detail::colormap(fluidray::Colormap::Coolwarm, k, 0.0f, 200.0f);
            const std::size_t i = 4 * (std::size_t(y) * out.width + x);
            for (int ch = 0; ch < 3; ++ch)
                out.rgba[i + ch] = uint8_t(std::lround(255 * c[ch]));
            out.rgba[i + 3] = 255;
        }
    return out;
}

int run(int argc, char** argv) {
    bench::Session session;
    CLI::App app{"bench_render_scale: dam break in every mode at 960x540 and 4K"};
    std::size_t particles = 586000;
    double fraction_4k = 0.125;
    bool full = false;
    int repeat = 2;
    std::vector<std::string> views{"auto", "close"}, resolutions{"960x540", "3840x2160"};
    std::string out = bench::results_path("render_scale.json");
    std::string heat_png = bench::results_path("render_kernels_heatmap.png");
    app.add_option("--particles", particles, "approximate particle count");
    app.add_option("--fraction-4k", fraction_4k,
                   "share of 4K rows rendered for the slow modes (AO, transparent, shadows)")
        ->check(CLI::Range(0.01, 1.0));
    app.add_flag("--full", full, "render every 4K image in full");
    app.add_option("--repeat", repeat, "interleaved rounds over the modes (fastest kept)")
        ->check(CLI::Range(1, 100));
    app.add_option("--views", views, "views to render")->check(CLI::IsMember({"auto", "close"}));
    app.add_option("--resolutions", resolutions, "resolutions to render")
        ->check(CLI::IsMember({"960x540", "3840x2160"}));
    app.add_option("--out", out, "JSON output file ('' = none)");
    app.add_option("--heat-map", heat_png, "kernels-per-ray heat map PNG ('' = none)");
    CLI11_PARSE(app, argc, argv);

    nlohmann::json build;
    const fluidray::SurfaceModel m = bench::dam_break_model(particles, &build);
    std::optional<fluidray::Scene> scene;
    const bench::Sample scene_t = bench::timed([&] { scene.emplace(m); });

    const nlohmann::json paper = {
        {"opaque", {{"960x540", 0.3}, {"3840x2160", 3.1}}},
        {"ao_shadows", {{"960x540", 10.5}, {"3840x2160", 166.4}}},
        {"transparent", {{"960x540", 2.7}, {"3840x2160", 28.2}}},
    };
    const fluidray::RenderMode modes[4] = {fluidray::RenderMode::Opaque,
                                           fluidray::RenderMode::Shadows, fluidray::RenderMode::AO,
                                           fluidray::RenderMode::Transparent};
    // Two views: the auto camera (what `--camera auto` gives) and a close one (eye at 0.4 of
    // that distance); `coverage` records the share of the pixels the fluid covers in each.
    const std::map<std::string, double> zoom{{"auto", 1.0}, {"close", 0.4}};
    nlohmann::json runs = nlohmann::json::array();
    for (const std::string& view : views)
        for (const std::string& key : resolutions) {
            const int w = key == "960x540" ? 960 : 3840, h = key == "960x540" ? 540 : 2160;
            fluidray::Camera cam = bench::auto_camera(m, double(w) / h);
            cam.eye = cam.target + zoom.at(view) * (cam.eye - cam.target);
            fluidray::RenderConfig cfg[4];
            double fraction[4];
            Timing last[4];
            fluidray::Image opaque_image;
            std::vector<std::function<bench::Sample()>> variants;
            for (int k = 0; k < 4; ++k) {
                cfg[k].width = w;
                cfg[k].height = h;
                cfg[k].mode = modes[k];
                fraction[k] = (w > 1000 && !full && k != 0) ? fraction_4k : 1.0;
                variants.push_back([&, k] {
                    last[k] = render_timed(*scene, cam, cfg[k], fraction[k],
                                           k == 0 ? &opaque_image : nullptr);
                    return bench::Sample{last[k].wall, last[k].cpu};
                });
            }
            if (w < 1000) render_timed(*scene, cam, cfg[0], 1.0); // warm-up
            const std::vector<bench::Series> t = bench::interleaved(repeat, variants);
            const double coverage = bench::coverage(opaque_image);
            for (int k = 0; k < 4; ++k) {
                const char* name = paper_mode_name(modes[k]);
                nlohmann::json r = {{"view", view},
                                    {"mode", name},
                                    {"resolution", key},
                                    {"render_s", t[k].best_wall()},
                                    {"render_cpu_s", t[k].best_cpu()},
                                    {"est_idle_2core_s", t[k].best_cpu() / 2.0},
                                    {"runs", t[k].runs_json()},
                                    {"cpu_ratio_to_opaque",
                                     bench::ratio(t[k].best_cpu(), t[0].best_cpu())},
                                    {"coverage", coverage},
                                    {"rendered_fraction", last[k].fraction},
                                    {"extrapolated", last[k].fraction < 1.0},
                                    {"kernels_per_ray", last[k].st.kernels_per_ray_mean},
                                    {"secondary_rays_rendered", last[k].st.secondary_rays}};
                if (paper.contains(name)) r["paper_desktop_s"] = paper[name][key];
                std::cerr << view << " " << name << " " << key << " cpu " << t[k].best_cpu()
                          << (last[k].fraction < 1 ? " (extrapolated)" : "") << "\n";
                runs.push_back(r);
            }
        }

    // Kernels per ray with and without offset culling (interleaved), and the heat map (paper
    // Fig. 4).
    const fluidray::Camera cam = bench::auto_camera(m, 960.0 / 540.0);
    fluidray::RenderConfig hc[2];
    fluidray::Image img[2];
    Timing last[2];
    std::vector<std::function<bench::Sample()>> variants;
    for (int k = 0; k < 2; ++k) {
        hc[k].width = 960;
        hc[k].height = 540;
        hc[k].kernel_counts = true;
        hc[k].offset_culling = k == 0 ? 0.5 : 0.0;
        variants.push_back([&, k] {
            last[k] = render_timed(*scene, cam, hc[k], 1.0, &img[k]);
            return bench::Sample{last[k].wall, last[k].cpu};
        });
    }
    const std::vector<bench::Series> ct = bench::interleaved(std::max(repeat, 2), variants);
    auto hit_mean = [](const fluidray::Image& im) {
        double s = 0;
        std::size_t n = 0;
        for (std::size_t i = 0; i < im.kernel_count.size(); ++i)
            if (im.kernel_count[i] > 0) {
                s += im.kernel_count[i];
                ++n;
            }
        return n ? s / n : 0.0;
    };
    if (!heat_png.empty()) fluidray::write_image(heat_png, heat_map(img[0], img[1]));

    nlohmann::json j;
    j["benchmark"] = "render_scale";
    j["scene"] = "dam_break (generate_dam_break, seed 1)";
    j["particles"] = m.stats.particles;
    j["thick_particles"] = m.thick_count();
    j["inner_particles"] = m.inner_count();
    j["preprocess_s"] = build["preprocess_s"];
    j["model_build"] = build;
    j["scene_build_s"] = scene_t.wall;
    j["scene_build_cpu_s"] = scene_t.cpu;
    j["repeat"] = repeat;
    j["ao_samples"] = fluidray::RenderConfig{}.ao_samples;
    j["strips"] = 16;
    j["note"] = "render_s: wall time on the shared machine; render_cpu_s: process CPU time; "
                "est_idle_2core_s = cpu/2, the expected wall time on two idle cores. Modes marked "
                "extrapolated were rendered on 16 evenly spaced row bands covering "
                "rendered_fraction of the image and scaled up. The modes of one view and "
                "resolution were rendered interleaved, fastest of `repeat` kept. "
                "paper_desktop_s: i7-6700K, 4 cores at 4 GHz.";
    j["runs"] = runs;
    j["kernels_per_ray"] = {
        {"culling_all_rays", last[0].st.kernels_per_ray_mean},
        {"no_culling_all_rays", last[1].st.kernels_per_ray_mean},
        {"culling_rays_with_kernels", hit_mean(img[0])},
        {"no_culling_rays_with_kernels", hit_mean(img[1])},
        {"culling_cpu_s", ct[0].best_cpu()},
        {"no_culling_cpu_s", ct[1].best_cpu()},
        {"cpu_ratio_off_over_on", bench::ratio(ct[1].best_cpu(), ct[0].best_cpu())},
        {"culling_runs", ct[0].runs_json()},
        {"no_culling_runs", ct[1].runs_json()},
        {"heat_map", "bench/results/render_kernels_heatmap.png (left: offset culling, right: "
                     "naive all-hit; blue 0 .. red 200)"}};
    j["machine"] = session.machine();
    return bench::emit(j, out) ? 0 : 1;
}
} // namespace

int main(int argc, char** argv) {
    return bench::guarded("bench_render_scale", [&] { return run(argc, argv); });
}
