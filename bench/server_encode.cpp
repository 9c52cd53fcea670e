// server_encode.cpp — what the frame server's encodings cost on a rendered dam-break frame at
// 960x540 and 1920x1080: encode seconds, bytes per frame and (JPEG) the error against the
// lossless image. Usage: bench_server_encode [--particles N] [--repeat R] [--out FILE]
#include "fluidray/render.hpp"
#include "render_common.hpp"
#include "server/encode.hpp"
#include <CLI/CLI.hpp>
#include <cmath>

namespace {

namespace srv = fluidray::server;

struct Variant {
    const char* name;
    srv::Encoding encoding;
    int quality, png_level;
};

// PSNR over RGB of a decoded JPEG against the original (alpha is dropped by JPEG).
double psnr_rgb(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
    double se = 0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        if (i % 4 == 3) continue;
        const double d = double(a[i]) - double(b[i]);
        se += d * d;
        ++n;
    }
    const double mse = se / double(n);
    return mse > 0 ? 10.0 * std::log10(255.0 * 255.0 / mse) : INFINITY;
}

} // namespace

int main(int argc, char** argv) {
    CLI::App app{"bench_server_encode"};
    std::size_t particles = 100000;
    int repeat = 5;
    std::string out = bench::results_path("server_encode.json");
    app.add_option("--particles", particles);
    app.add_option("--repeat", repeat);
    app.add_option("--out", out, "result file ('' = stdout only)");
    CLI11_PARSE(app, argc, argv);
    bench::Session session;

    nlohmann::json build;
    const fluidray::SurfaceModel model = bench::dam_break_model(particles, &build);
    fluidray::Scene scene(model);
    const std::vector<Variant> variants = {
        {"jpeg_q50", srv::Encoding::Jpeg, 50, 0},  {"jpeg_q80", srv::Encoding::Jpeg, 80, 0},
        {"jpeg_q95", srv::Encoding::Jpeg, 95, 0},  {"png_level1", srv::Encoding::Png, 0, 1},
        {"png_level6", srv::Encoding::Png, 0, 6},  {"raw", srv::Encoding::Raw, 0, 0}};

    nlohmann::json sizes = nlohmann::json::array();
    for (const auto& [w, h] : {std::pair{960, 540}, std::pair{1920, 1080}}) {
        fluidray::RenderConfig rc;
        rc.width = w;
        rc.height = h;
        rc.colour_map = true; // the speed attribute through viridis: a realistic colourful frame
        fluidray::RenderStats rs;
        const fluidray::Image img = fluidray::render(scene, bench::auto_camera(model, double(w) / h),
                                                     rc, &rs);
        std::vector<std::function<bench::Sample()>> runs;
        std::vector<std::size_t> bytes(variants.size());
        for (std::size_t i = 0; i < variants.size(); ++i)
            runs.push_back([&, i] {
                const Variant& v = variants[i];
                std::vector<uint8_t> enc;
                const bench::Sample s = bench::timed([&] {
                    enc = srv::encode(img.rgba.data(), w, h, v.encoding, v.quality, v.png_level);
                });
                bytes[i] = enc.size();
                return s;
            });
        const std::vector<bench::Series> series = bench::interleaved(repeat, runs);
        nlohmann::json encodings = nlohmann::json::object();
        const double raw_bytes = 4.0 * w * h;
        for (std::size_t i = 0; i < variants.size(); ++i) {
            const Variant& v = variants[i];
            nlohmann::json e = {{"encode_s", series[i].best_wall()},
                                {"encode_cpu_s", series[i].best_cpu()},
                                {"frames_per_s", bench::ratio(1.0, series[i].best_wall())},
                                {"bytes", bytes[i]},
                                {"bytes_vs_raw", bytes[i] / raw_bytes},
                                {"runs", series[i].runs_json()}};
            if (v.encoding == srv::Encoding::Jpeg) {
                int dw = 0, dh = 0;
                const auto enc = srv::encode(img.rgba.data(), w, h, v.encoding, v.quality);
                e["psnr_rgb_db"] = psnr_rgb(srv::decode_jpeg(enc, dw, dh), img.rgba);
            }
            encodings[v.name] = e;
        }
        const std::size_t png1 = 3, png6 = 4;
        sizes.push_back({{"width", w},
                         {"height", h},
                         {"render_s", rs.render_s},
                         {"encodings", encodings},
                         {"png_level1_speedup_vs_level6",
                          bench::ratio(series[png6].best_wall(), series[png1].best_wall())},
                         {"png_level1_bytes_vs_level6",
                          bench::ratio(double(bytes[png1]), double(bytes[png6]))},
                         {"jpeg_q80_encode_vs_render",
                          bench::ratio(series[1].best_wall(), rs.render_s)}});
    }
    const nlohmann::json result = {{"benchmark", "server_encode"},
                                   {"particles", particles},
                                   {"model_build", build},
                                   {"repeat", repeat},
                                   {"mode", "opaque, colour-mapped speed"},
                                   {"sizes", sizes},
                                   {"machine", session.machine()}};
    return bench::emit(result, out) ? 0 : 1;
}
