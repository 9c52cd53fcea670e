// render_scale.cpp — the 586 000-particle dam break at 960x540 and 3840x2160 in every mode,
// beside the paper's desktop figures; kernels per ray with and without offset culling and the
// Figure-4-style heat map of kernels gathered per primary ray.
#include "fluidray/io.hpp"
#include "render/colormap.hpp"
#include "render_common.hpp"
#include <CLI/CLI.hpp>
#include <algorithm>

namespace {

struct Timing {
    double wall = 0, cpu = 0, fraction = 1;
    fluidray::RenderStats st;
};

// Renders `strips` evenly spaced horizontal bands covering `fraction` of the rows (all rows
// when fraction >= 1) and extrapolates the time to the whole image: sort-first style sampling
// of the image, so every part of the view is represented.
Timing timed(const fluidray::Scene& scene, const fluidray::Camera& cam,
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

} // namespace

int main(int argc, char** argv) {
    CLI::App app{"bench_render_scale: dam break in every mode at 960x540 and 4K"};
    std::size_t particles = 586000;
    double fraction_4k = 0.125;
    bool full = false;
    std::string out = bench::results_path("render_scale.json");
    app.add_option("--particles", particles, "approximate particle count");
    app.add_option("--fraction-4k", fraction_4k,
                   "share of 4K rows rendered for the slow modes (AO, transparent, shadows)");
    app.add_flag("--full", full, "render every 4K image in full");
    app.add_option("--out", out, "JSON output file ('' = none)");
    CLI11_PARSE(app, argc, argv);

    double pre = 0;
    const fluidray::SurfaceModel m = bench::cached_dam_break_model(particles, &pre);
    const auto tb = std::chrono::steady_clock::now();
    fluidray::Scene scene(m);
    const double build_s = bench::seconds_since(tb);

    const nlohmann::json paper = {
        {"opaque", {{"960x540", 0.3}, {"3840x2160", 3.1}}},
        {"ao_shadows", {{"960x540", 10.5}, {"3840x2160", 166.4}}},
        {"transparent", {{"960x540", 2.7}, {"3840x2160", 28.2}}},
    };
    nlohmann::json runs = nlohmann::json::array();
    // Two views: the auto camera (what `--camera auto` gives; the long tank covers ~8 % of
    // the pixels) and a close one (eye at 0.4 of that distance; the fluid fills ~45 %).
    for (auto view : {std::pair<const char*, double>{"auto", 1.0},
                      std::pair<const char*, double>{"close", 0.4}})
        for (auto res : {std::pair<int, int>{960, 540}, std::pair<int, int>{3840, 2160}}) {
            fluidray::Camera cam = bench::auto_camera(m, double(res.first) / res.second);
            cam.eye = cam.target + view.second * (cam.eye - cam.target);
            for (auto mode : {fluidray::RenderMode::Opaque, fluidray::RenderMode::Shadows,
                              fluidray::RenderMode::AO, fluidray::RenderMode::Transparent}) {
                fluidray::RenderConfig cfg;
                cfg.width = res.first;
                cfg.height = res.second;
                cfg.mode = mode;
                const bool big = res.first > 1000;
                double fraction = 1.0;
                if (big && !full && mode != fluidray::RenderMode::Opaque) fraction = fraction_4k;
                if (!big && mode == fluidray::RenderMode::Opaque)
                    timed(scene, cam, cfg, 1.0); // warm-up
                const Timing t = timed(scene, cam, cfg, fraction);
                const std::string key =
                    std::to_string(res.first) + "x" + std::to_string(res.second);
                nlohmann::json r = {{"view", view.first},
                                    {"mode", paper_mode_name(mode)},
                                    {"resolution", key},
                                    {"render_s", t.wall},
                                    {"render_cpu_s", t.cpu},
                                    {"est_idle_2core_s", t.cpu / 2.0},
                                    {"rendered_fraction", t.fraction},
                                    {"extrapolated", t.fraction < 1.0},
                                    {"kernels_per_ray", t.st.kernels_per_ray_mean},
                                    {"secondary_rays_rendered", t.st.secondary_rays}};
                if (paper.contains(paper_mode_name(mode)))
                    r["paper_desktop_s"] = paper[paper_mode_name(mode)][key];
                std::cerr << view.first << " " << paper_mode_name(mode) << " " << key << " wall "
                          << t.wall << " cpu " << t.cpu << (t.fraction < 1 ? " (extrapolated)" : "")
                          << "\n";
                runs.push_back(r);
            }
        }

    // Kernels per ray with and without offset culling, and the heat map (paper Fig. 4).
    const fluidray::Camera cam = bench::auto_camera(m, 960.0 / 540.0);
    fluidray::RenderConfig hc;
    hc.width = 960;
    hc.height = 540;
    hc.kernel_counts = true;
    fluidray::Image with, without;
    const Timing on = timed(scene, cam, hc, 1.0, &with);
    hc.offset_culling = 0.0;
    const Timing off = timed(scene, cam, hc, 1.0, &without);
    auto hit_mean = [](const fluidray::Image& img) {
        double s = 0;
        std::size_t n = 0;
        for (std::size_t i = 0; i < img.kernel_count.size(); ++i)
            if (img.kernel_count[i] > 0) {
                s += img.kernel_count[i];
                ++n;
            }
        return n ? s / n : 0.0;
    };
    const std::string png = bench::results_path("render_kernels_heatmap.png");
    fluidray::write_image(png, heat_map(with, without));

    nlohmann::json j;
    j["benchmark"] = "render_scale";
    j["scene"] = "dam_break (generate_dam_break, seed 1)";
    j["particles"] = m.stats.particles;
    j["thick_particles"] = m.thick_count();
    j["inner_particles"] = m.inner_count();
    j["preprocess_s"] = pre;
    j["scene_build_s"] = build_s;
    j["machine"] = bench::machine();
    j["note"] = "render_s: wall time on the shared machine; render_cpu_s: process CPU time; "
                "est_idle_2core_s = cpu/2, the expected wall time on two idle cores. Modes marked "
                "extrapolated were rendered on 16 evenly spaced row bands covering "
                "rendered_fraction of the image and scaled up. paper_desktop_s: i7-6700K, 4 cores "
                "at 4 GHz.";
    j["runs"] = runs;
    j["kernels_per_ray"] = {{"culling_all_rays", on.st.kernels_per_ray_mean},
                            {"no_culling_all_rays", off.st.kernels_per_ray_mean},
                            {"culling_rays_with_kernels", hit_mean(with)},
                            {"no_culling_rays_with_kernels", hit_mean(without)},
                            {"culling_cpu_s", on.cpu},
                            {"no_culling_cpu_s", off.cpu},
                            {"heat_map", "bench/results/render_kernels_heatmap.png (left: offset "
                                         "culling, right: naive all-hit; blue 0 .. red 200)"}};
    bench::emit(j, out);
    return 0;
}
