// render_floor.cpp — our opaque render against the floor: Embree's native spheres
// (RTC_GEOMETRY_TYPE_SPHERE_POINT, radius 0.5 h, one per particle, first hit only), same camera
// and size, on the shared SPlisHSPlasH frame and a generated dam break; scene build times of
// both (and of our scene at BuildQuality::Low, with its render time); error of the default
// render against the reference. With --baseline (an older build of
// this program) each figure is also taken from that build, interleaved, for the speed-up.
//
// The measurements run in worker processes (this program with --worker, and the baseline's),
// each holding the models, so that two builds of the renderer are timed in the same run, A B A B.
#include "render/camera.hpp"
#include "render_worker.hpp"
#include <CLI/CLI.hpp>
#include <embree3/rtcore.h>
#include <limits>
#include <memory>
#include <sstream>

namespace {

using bench::best_of;
using bench::colour_json;
using bench::error_json;
using bench::parse_size;
using bench::read_raw;

// ---- worker: holds the models and the scenes, answers one JSON line per command -----------

// One scene's particles (for the floor) and model (for ours).
struct Loaded {
    bench::SceneInput input;
    fluidray::SurfaceModel model;
    std::unique_ptr<fluidray::Scene> ours, low; // BuildQuality High (the default) and Low
    RTCScene floor = nullptr;
};

RTCDevice floor_device() {
    static RTCDevice d = rtcNewDevice(nullptr);
    return d;
}

// The floor's scene: one Embree sphere of radius 0.5 h per particle, in model coordinates
// (as ours), default build quality.
RTCScene build_floor(const Loaded& L) {
    const fluidray::ParticleFrame fr = L.input.frame();
    const std::size_t n = fr.count;
    RTCDevice dev = floor_device();
    RTCScene s = rtcNewScene(dev);
    RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_SPHERE_POINT);
    float* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0,
                                                           RTC_FORMAT_FLOAT4, 16, n));
    for (std::size_t i = 0; i < n; ++i) {
        for (int a = 0; a < 3; ++a)
            v[4 * i + a] = float(L.input.data.position[3 * i + a] - L.model.origin[a]);
        v[4 * i + 3] = float(0.5 * fr.h(i));
    }
    rtcCommitGeometry(g);
    rtcAttachGeometry(s, g);
    rtcReleaseGeometry(g);
    rtcCommitScene(s);
    return s;
}

// First hit of the floor's spheres through every pixel: the tiles, schedule and ray generation
// of render(), depth only.
fluidray::Image render_floor(const Loaded& L, const fluidray::Camera& cam, int W, int H) {
    const fluidray::detail::PinholeRays rays(cam, W, H);
    const Eigen::Vector3d org = cam.eye - L.model.origin;
    fluidray::Image img;
    img.width = W;
    img.height = H;
    img.depth.assign(std::size_t(W) * H, std::numeric_limits<float>::infinity());
    const int ts = 32, tx = (W + ts - 1) / ts, ty = (H + ts - 1) / ts;
#pragma omp parallel
    {
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
#pragma omp for schedule(dynamic, 1)
        for (int tile = 0; tile < tx * ty; ++tile) {
            const int x0 = (tile % tx) * ts, y0 = (tile / tx) * ts;
            for (int y = y0; y < std::min(y0 + ts, H); ++y)
                for (int x = x0; x < std::min(x0 + ts, W); ++x) {
                    const Eigen::Vector3d d = rays.direction(x, y);
                    RTCRayHit rh;
                    rh.ray.org_x = float(org.x());
                    rh.ray.org_y = float(org.y());
                    rh.ray.org_z = float(org.z());
                    rh.ray.dir_x = float(d.x());
                    rh.ray.dir_y = float(d.y());
                    rh.ray.dir_z = float(d.z());
                    rh.ray.tnear = 0.0f;
                    rh.ray.tfar = std::numeric_limits<float>::infinity();
                    rh.ray.time = 0.0f;
                    rh.ray.mask = ~0u;
                    rh.ray.id = 0;
                    rh.ray.flags = 0;
                    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
                    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
                    rtcIntersect1(L.floor, &ctx, &rh);
                    if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID)
                        img.depth[std::size_t(y) * W + x] = rh.ray.tfar;
                }
        }
    }
    return img;
}

nlohmann::json load_scene(std::map<std::string, Loaded>& scenes, const std::string& name,
                          std::size_t particles) {
    Loaded& L = scenes[name];
    const double w0 = bench::wall_s();
    L.input = bench::scene_input(name, particles);
    L.model = fluidray::preprocess(L.input.frame(), L.input.config);
    return {{"particles", L.input.data.count()},
            {"thick", L.model.thick_count()},
            {"inner", L.model.inner_count()},
            {"h_avg", L.model.h_avg},
            {"load_s", bench::wall_s() - w0},
            {"preprocess_s", L.model.stats.total_s}};
}

// Commands (one per line; the reply is one JSON line):
//   load <scene> <particles>
//   build <scene> ours|low|floor
//   render <scene> <zoom> <W> <H> ours|low|adaptive|floor|reference [raw image path]
int worker() {
    std::map<std::string, Loaded> scenes;
    return bench::serve([&](const std::string& cmd, const std::string& name,
                            std::istringstream& in) {
        std::string what;
        nlohmann::json r; // null: an unknown command
        if (cmd == "load") {
            std::size_t particles = 0;
            in >> particles;
            r = load_scene(scenes, name, particles);
        } else if (cmd == "build") {
            in >> what;
            Loaded& L = scenes.at(name);
            const bench::Sample s = bench::timed([&] {
                if (what == "ours" || what == "low") {
                    auto& scene = what == "ours" ? L.ours : L.low;
                    scene.reset(); // the old BVH out of memory before the new one
                    scene = std::make_unique<fluidray::Scene>(
                        L.model, std::vector<fluidray::TriangleMesh>{},
                        what == "ours" ? fluidray::BuildQuality::High
                                       : fluidray::BuildQuality::Low);
                } else {
                    if (L.floor) rtcReleaseScene(L.floor);
                    L.floor = build_floor(L);
                }
            });
            r = {{"wall_s", s.wall}, {"cpu_s", s.cpu}};
        } else if (cmd == "render") {
            double zoom = 1;
            int W = 0, H = 0;
            std::string depth_path;
            in >> zoom >> W >> H >> what >> depth_path;
            const Loaded& L = scenes.at(name);
            const fluidray::Camera cam = bench::view_camera(L.model, zoom, W, H);
            fluidray::Image img;
            fluidray::RenderStats st;
            const bench::Sample s = bench::timed([&] {
                if (what == "floor") {
                    img = render_floor(L, cam, W, H);
                } else {
                    fluidray::RenderConfig cfg;
                    cfg.width = W;
                    cfg.height = H;
                    cfg.reference = what == "reference";
                    cfg.adaptive = what == "adaptive";
                    img = fluidray::render(what == "low" ? *L.low : *L.ours, cam, cfg, &st);
                }
            });
            if (!depth_path.empty()) bench::write_raw(depth_path, img);
            r = {{"wall_s", s.wall}, {"cpu_s", s.cpu}, {"coverage", bench::coverage(img)}};
            if (what != "floor") {
                r["kernels_per_ray"] = st.kernels_per_ray_mean;
                r["samples_per_ray"] = st.samples_per_ray_mean;
                r["full_pass_rays"] = st.full_pass_rays;
                r["rays_fraction"] = double(st.rays) / (double(W) * H);
            }
        }
        return r;
    });
}

// ---- driver: starts the workers, interleaves their measurements, writes the JSON ----------

int run(int argc, char** argv) {
    CLI::App app{"bench_render_floor: opaque render against Embree's native spheres"};
    bool as_worker = false;
    std::vector<std::string> scenes{"splishsplash", "dam_break"}, sizes{"960x540", "3840x2160"};
    std::size_t particles = 586000;
    std::map<std::string, double> close_zoom = bench::default_close_zoom();
    int repeat = 3;
    std::string baseline, error_size = "960x540";
    std::string out = bench::results_path("render_floor.json");
    app.add_flag("--worker", as_worker, "internal: serve measurements on stdin/stdout");
    app.add_option("--scenes", scenes)->check(CLI::IsMember({"splishsplash", "dam_break"}));
    app.add_option("--sizes", sizes, "image sizes WxH");
    app.add_option("--particles", particles, "dam break size");
    for (auto& [sc, zoom] : close_zoom)
        app.add_option("--close-zoom-" + sc, zoom, "close view: eye at this fraction of auto's");
    app.add_option("--repeat", repeat, "interleaved rounds (fastest kept)")
        ->check(CLI::Range(1, 100));
    app.add_option("--baseline", baseline, "an older build of bench_render_floor to compare");
    std::string baseline_label;
    app.add_option("--baseline-label", baseline_label, "what the baseline is (its commit)");
    app.add_option("--error-size", error_size, "size of the error measurement ('' = none)");
    app.add_option("--out", out, "JSON output file ('' = none)");
    CLI11_PARSE(app, argc, argv);
    if (as_worker) return worker();

    bench::Session session;
    bench::Worker cur(bench::self_exe());
    std::unique_ptr<bench::Worker> base;
    if (!baseline.empty()) base = std::make_unique<bench::Worker>(baseline);
    const bench::TempDir temp("render_floor");
    const std::string& tmp = temp.path();

    nlohmann::json j;
    j["benchmark"] = "render_floor";
    j["repeat"] = repeat;
    j["baseline"] = baseline.empty() ? nlohmann::json(nullptr)
                    : baseline_label.empty()
                        ? nlohmann::json(std::filesystem::path(baseline).filename())
                        : nlohmann::json(baseline_label);
    j["scenes"] = nlohmann::json::array();
    for (const std::string& sc : scenes) {
        nlohmann::json S;
        S["scene"] = sc;
        S["model"] = cur.ask("load " + sc + " " + std::to_string(particles));
        if (base) base->ask("load " + sc + " " + std::to_string(particles));
        const double h_avg = S["model"]["h_avg"];
        std::vector<nlohmann::json> b_ours, b_floor, b_base, b_low;
        for (int r = 0; r < repeat; ++r) {
            b_ours.push_back(cur.ask("build " + sc + " ours"));
            if (base) b_base.push_back(base->ask("build " + sc + " ours"));
            b_floor.push_back(cur.ask("build " + sc + " floor"));
            b_low.push_back(cur.ask("build " + sc + " low"));
        }
        S["build"] = {{"ours", best_of(b_ours)}, {"floor", best_of(b_floor)}, {"low", best_of(b_low)}};
        S["build"]["low_over_floor_cpu"] =
            bench::ratio(S["build"]["low"]["cpu_s"], S["build"]["floor"]["cpu_s"]);
        S["build"]["ours_over_floor_cpu"] =
            bench::ratio(S["build"]["ours"]["cpu_s"], S["build"]["floor"]["cpu_s"]);
        S["build"]["ours_over_floor_wall"] =
            bench::ratio(S["build"]["ours"]["wall_s"], S["build"]["floor"]["wall_s"]);
        if (base) {
            S["build"]["baseline"] = best_of(b_base);
            S["build"]["speedup_cpu"] =
                bench::ratio(S["build"]["baseline"]["cpu_s"], S["build"]["ours"]["cpu_s"]);
        }
        S["renders"] = nlohmann::json::array();
        const std::map<std::string, double> views{{"auto", 1.0}, {"close", close_zoom.at(sc)}};
        for (const auto& [view, zoom] : views) {
            for (const std::string& size : sizes) {
                const auto [W, H] = parse_size(size);
                const std::string cam = sc + " " + std::to_string(zoom) + " " +
                                        std::to_string(W) + " " + std::to_string(H);
                std::vector<nlohmann::json> ro, rf, rb, rl, ra;
                for (int r = 0; r < repeat; ++r) {
                    ro.push_back(cur.ask("render " + cam + " ours"));
                    if (base) rb.push_back(base->ask("render " + cam + " ours"));
                    rf.push_back(cur.ask("render " + cam + " floor"));
                    rl.push_back(cur.ask("render " + cam + " low"));
                    ra.push_back(cur.ask("render " + cam + " adaptive"));
                }
                nlohmann::json R = {{"view", view}, {"size", size}, {"zoom", zoom}};
                R["ours"] = best_of(ro);
                R["floor"] = best_of(rf);
                R["low"] = best_of(rl); // the same image (tests): only the time differs
                R["low_over_ours_cpu"] = bench::ratio(R["low"]["cpu_s"], R["ours"]["cpu_s"]);
                R["adaptive"] = best_of(ra);
                R["adaptive_over_ours_cpu"] =
                    bench::ratio(R["adaptive"]["cpu_s"], R["ours"]["cpu_s"]);
                R["ours_over_floor_cpu"] = bench::ratio(R["ours"]["cpu_s"], R["floor"]["cpu_s"]);
                R["ours_over_floor_wall"] =
                    bench::ratio(R["ours"]["wall_s"], R["floor"]["wall_s"]);
                if (base) {
                    R["baseline"] = best_of(rb);
                    R["speedup_cpu"] = bench::ratio(R["baseline"]["cpu_s"], R["ours"]["cpu_s"]);
                    R["speedup_wall"] =
                        bench::ratio(R["baseline"]["wall_s"], R["ours"]["wall_s"]);
                }
                if (size == error_size) {
                    // Default against the reference (and the baseline's default and the
                    // adaptive render against it; the adaptive colours against the default's).
                    const std::string ref = tmp + "/ref.f32", def = tmp + "/def.f32";
                    R["reference"] = cur.ask("render " + cam + " reference " + ref);
                    cur.ask("render " + cam + " ours " + def);
                    const fluidray::Image a = read_raw(def, W, H), b = read_raw(ref, W, H);
                    R["error"] = error_json(fluidray::compare_depth(a, b, h_avg));
                    cur.ask("render " + cam + " adaptive " + def);
                    const fluidray::Image c = read_raw(def, W, H);
                    R["adaptive_error"] = error_json(fluidray::compare_depth(c, b, h_avg));
                    R["adaptive_colour"] = colour_json(c, a);
                    if (base) {
                        const std::string old = tmp + "/baseline.f32";
                        base->ask("render " + cam + " ours " + old);
                        R["baseline_error"] = error_json(
                            fluidray::compare_depth(read_raw(old, W, H), b, h_avg));
                    }
                }
                std::cerr << sc << " " << view << " " << size << ": ours "
                          << R["ours"]["cpu_s"] << " CPU-s, floor " << R["floor"]["cpu_s"]
                          << ", ratio " << R["ours_over_floor_cpu"] << "\n";
                S["renders"].push_back(R);
            }
        }
        j["scenes"].push_back(S);
    }
    j["note"] = "CPU s = process CPU time of the worker during the call (est. idle 2-core wall = "
                "CPU / 2); fastest of `repeat` interleaved rounds; the floor is first hit only";
    j["machine"] = session.machine();
    return bench::emit(j, out) ? 0 : 1;
}

} // namespace

int main(int argc, char** argv) {
    return bench::guarded("bench_render_floor", [&] { return run(argc, argv); });
}
