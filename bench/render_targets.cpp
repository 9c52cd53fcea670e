// render_targets.cpp — the figures of issue 10's table that bench_render_floor does not take,
// on the shared SPlisHSPlasH frame and the generated dam break:
//   modes     every mode (opaque, shadows, AO + shadows, transparent) in the auto and the
//             close view at 960x540 and 4K, and at 960x540 each one's error against the
//             reference renderer in the same mode;
//   timestep  a fresh particle frame to its first 960x540 opaque image (auto view):
//             preprocess, Scene build and render timed end to end in one fresh process;
//   memory    resident memory at the peaks of preprocessing and of the Scene build, in a fresh
//             process, with the main holders counted.
// Every measurement runs in a worker process (this program with --worker, or --baseline's),
// the renders interleaved with the baseline's (A B A B), the timesteps and the memory each in
// a process of their own so that nothing of an earlier round is warm or resident.
#include "fluidray/names.hpp"
#include "render/scene.hpp"
#include "render_worker.hpp"
#include <CLI/CLI.hpp>
#include <atomic>
#include <malloc.h>
#include <memory>
#include <sstream>
#include <sys/resource.h>

namespace {

using bench::best_of;

// ---- worker ---------------------------------------------------------------------------------

struct Loaded {
    fluidray::SurfaceModel model;
    std::unique_ptr<fluidray::Scene> scene;
};

nlohmann::json sample_json(const bench::Sample& s) {
    return {{"wall_s", s.wall}, {"cpu_s", s.cpu}};
}

// VmRSS and VmHWM (peak RSS) of this process, in bytes.
struct Resident {
    double rss = 0, peak = 0;
};

Resident resident() {
    std::ifstream f("/proc/self/status");
    Resident r;
    for (std::string line; std::getline(f, line);) {
        std::istringstream in(line);
        std::string key;
        double kb = 0;
        in >> key >> kb;
        if (key == "VmRSS:") r.rss = 1024 * kb;
        if (key == "VmHWM:") r.peak = 1024 * kb;
    }
    return r;
}

// Freed heap back to the system, then VmHWM reset to the current RSS (Linux >= 4.0), so that
// the next peak is the next stage's own.
void start_peak() {
    malloc_trim(0);
    std::ofstream f("/proc/self/clear_refs");
    f << "5";
    f.close();
    if (!f) throw std::runtime_error("cannot reset VmHWM through /proc/self/clear_refs");
}

// What Embree holds (BVH nodes, primitive references, build scratch), from its memory monitor.
struct EmbreeBytes {
    std::atomic<long long> now{0}, peak{0};
};

bool embree_monitor(void* user, ssize_t bytes, bool) {
    auto* m = static_cast<EmbreeBytes*>(user);
    const long long v = m->now.fetch_add(bytes) + bytes;
    for (long long p = m->peak.load(); v > p && !m->peak.compare_exchange_weak(p, v);) {
    }
    return true;
}

template <class V> double bytes_of(const V& v) { return double(v.capacity() * sizeof(v[0])); }

nlohmann::json model_bytes(const fluidray::SurfaceModel& m) {
    nlohmann::json j = {{"centre", bytes_of(m.centre)},
                        {"G", bytes_of(m.G)},
                        {"bounds", bytes_of(m.bounds)},
                        {"coeff", bytes_of(m.coeff)},
                        {"source_index", bytes_of(m.source_index)},
                        {"attribute", bytes_of(m.attribute)},
                        {"inner_centre", bytes_of(m.inner_centre)},
                        {"inner_radius", bytes_of(m.inner_radius)}};
    double sum = 0;
    for (const auto& [k, v] : j.items())
        sum += v.get<double>();
    j["total"] = sum;
    return j;
}

double frame_bytes(const fluidray::ParticleData& d) {
    double b = bytes_of(d.position) + bytes_of(d.velocity) + bytes_of(d.smoothing_length) +
               bytes_of(d.kind);
    for (const auto& a : d.attributes)
        b += bytes_of(a);
    return b;
}

fluidray::RenderConfig render_config(int W, int H, fluidray::RenderMode mode, bool reference) {
    fluidray::RenderConfig cfg;
    cfg.width = W;
    cfg.height = H;
    cfg.mode = mode;
    cfg.reference = reference;
    return cfg;
}

// One timestep in this process: preprocess, Scene build, opaque render of the auto view, each
// timed, and their sum end to end. With `memory`, the resident memory at each stage's peak
// (this slows the stages: it trims the heap between them).
nlohmann::json timestep(const std::string& name, std::size_t particles, int threads,
                        fluidray::BuildQuality quality, int W, int H, bool memory) {
    // The Embree device exists before the frame, as in a service that has rendered before
    // (its start-up is neither timed nor counted); held, since scenes share it only while alive.
    const std::shared_ptr<RTCDeviceTy> device = fluidray::detail::shared_device();
    EmbreeBytes embree;
    if (memory) rtcSetDeviceMemoryMonitorFunction(device.get(), embree_monitor, &embree);
    const Resident r_start = resident();
    bench::SceneInput in = bench::scene_input(name, particles);
    in.config.threads = threads;
    const fluidray::ParticleFrame frame = in.frame();
    if (memory) start_peak();
    const Resident r0 = resident();
    fluidray::SurfaceModel model;
    std::unique_ptr<fluidray::Scene> scene;
    fluidray::Image img;
    nlohmann::json r;
    const double w0 = bench::wall_s(), c0 = bench::process_cpu_s();
    r["preprocess"] =
        sample_json(bench::timed([&] { model = fluidray::preprocess(frame, in.config); }));
    const Resident r1 = resident();
    if (memory) start_peak();
    const Resident r1t = resident();
    r["scene"] = sample_json(bench::timed([&] {
        scene = std::make_unique<fluidray::Scene>(model, std::vector<fluidray::TriangleMesh>{},
                                                  quality);
    }));
    const Resident r2 = resident();
    r["render"] = sample_json(bench::timed([&] {
        img = fluidray::render(*scene, bench::view_camera(model, 1.0, W, H),
                               render_config(W, H, fluidray::RenderMode::Opaque, false));
    }));
    r["total"] = {{"wall_s", bench::wall_s() - w0}, {"cpu_s", bench::process_cpu_s() - c0}};
    r["particles"] = in.data.count();
    r["thick"] = model.thick_count();
    r["inner"] = model.inner_count();
    r["coverage"] = bench::coverage(img);
    r["threads"] = threads;
    if (!memory) return r;
    const fluidray::Scene::Impl& S = scene->impl();
    const double n = double(in.data.count());
    const double records = bytes_of(S.kernels) + bytes_of(S.kernel_bounds) + bytes_of(S.inner);
    const nlohmann::json mb = model_bytes(model);
    r["memory"] = {
        {"frame_bytes", frame_bytes(in.data)},
        {"frame_rss_bytes", r0.rss - r_start.rss},
        {"preprocess_peak_bytes", r1.peak - r0.rss},
        {"after_preprocess_bytes", r1t.rss - r0.rss},
        {"scene_peak_bytes", r2.peak - r0.rss},
        {"after_scene_bytes", r2.rss - r0.rss},
        {"peak_bytes", std::max(r1.peak, r2.peak) - r0.rss},
        {"model", mb},
        {"scene_model_copy_bytes", model_bytes(S.model)["total"]},
        {"scene_records",
         {{"kernels", bytes_of(S.kernels)},
          {"kernel_bounds", bytes_of(S.kernel_bounds)},
          {"inner", bytes_of(S.inner)},
          {"total", records}}},
        {"embree_peak_bytes", double(embree.peak.load())},
        {"embree_bytes", double(embree.now.load())},
        {"preprocess_workspace_peak_bytes", r1.peak - r0.rss - mb["total"].get<double>()},
    };
    nlohmann::json per = nlohmann::json::object();
    for (const char* k : {"preprocess_peak_bytes", "scene_peak_bytes", "peak_bytes",
                          "after_scene_bytes", "frame_bytes"})
        per[k] = r["memory"][k].get<double>() / n;
    r["memory"]["per_particle"] = per;
    return r;
}

// Commands (one per line; the reply is one JSON line):
//   load <scene> <particles>                 preprocess and build the Scene (default quality)
//   render <scene> <zoom> <W> <H> <mode> default|reference [raw image path]
//   timestep <scene> <particles> <threads> high|low <W> <H> [memory]
int worker() {
    std::map<std::string, Loaded> scenes;
    return bench::serve([&](const std::string& cmd, const std::string& name,
                            std::istringstream& in) {
        nlohmann::json r; // null: an unknown command
        if (cmd == "load") {
            std::size_t particles = 0;
            in >> particles;
            Loaded& L = scenes[name];
            const bench::SceneInput input = bench::scene_input(name, particles);
            L.model = fluidray::preprocess(input.frame(), input.config);
            L.scene = std::make_unique<fluidray::Scene>(L.model);
            r = {{"particles", input.data.count()},
                 {"thick", L.model.thick_count()},
                 {"inner", L.model.inner_count()},
                 {"h_avg", L.model.h_avg}};
        } else if (cmd == "render") {
            double zoom = 1;
            int W = 0, H = 0;
            std::string mode_text, what, path;
            in >> zoom >> W >> H >> mode_text >> what >> path;
            fluidray::RenderMode mode;
            if (!fluidray::parse_name(mode_text, mode))
                throw std::runtime_error("unknown mode '" + mode_text + "'");
            const Loaded& L = scenes.at(name);
            const fluidray::RenderConfig cfg = render_config(W, H, mode, what == "reference");
            const fluidray::Camera cam = bench::view_camera(L.model, zoom, W, H);
            fluidray::Image img;
            fluidray::RenderStats st;
            r = sample_json(
                bench::timed([&] { img = fluidray::render(*L.scene, cam, cfg, &st); }));
            if (!path.empty()) bench::write_raw(path, img);
            r["coverage"] = bench::coverage(img);
            r["kernels_per_ray"] = st.kernels_per_ray_mean;
            r["secondary_per_pixel"] = double(st.secondary_rays) / (double(W) * H);
        } else if (cmd == "timestep") {
            std::size_t particles = 0;
            int threads = 0, W = 0, H = 0;
            std::string quality, memory;
            in >> particles >> threads >> quality >> W >> H >> memory;
            r = timestep(name, particles, threads,
                         quality == "low" ? fluidray::BuildQuality::Low
                                          : fluidray::BuildQuality::High,
                         W, H, memory == "memory");
        }
        return r;
    });
}

// ---- driver ---------------------------------------------------------------------------------

// The renders: every mode in the auto and the close view at 960x540 (with its error) and 4K.
const std::vector<fluidray::RenderMode> kModes = {fluidray::RenderMode::Opaque,
                                                  fluidray::RenderMode::Shadows,
                                                  fluidray::RenderMode::AO,
                                                  fluidray::RenderMode::Transparent};
const std::vector<std::string> kSizes = {"960x540", "3840x2160"};

nlohmann::json modes(bench::Worker& cur, bench::Worker* base, const std::string& sc, double zoom,
                     int repeat, double once_above, const std::string& error_size, double h_avg,
                     const std::string& tmp) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& [view, z] : {std::pair<std::string, double>{"auto", 1.0}, {"close", zoom}})
        for (const std::string& size : kSizes) {
            double opaque_cpu = 0;
            for (const fluidray::RenderMode mode : kModes) {
                const auto [W, H] = bench::parse_size(size);
                const std::string cam = sc + " " + std::to_string(z) + " " + std::to_string(W) +
                                        " " + std::to_string(H) + " " + fluidray::mode_name(mode);
                const bool with_error = size == error_size;
                const std::string def = tmp + "/default.f32", ref = tmp + "/reference.f32";
                std::vector<nlohmann::json> ro, rb;
                for (int r = 0; r < repeat; ++r) {
                    // The image is kept for the error (writing it is not timed).
                    ro.push_back(cur.ask("render " + cam + " default" + (with_error ? " " + def : "")));
                    if (base) rb.push_back(base->ask("render " + cam + " default"));
                    if (ro[0]["cpu_s"].get<double>() > once_above) break;
                }
                nlohmann::json R = {{"mode", fluidray::mode_name(mode)}, {"size", size},
                                    {"view", view}, {"zoom", z}};
                R["ours"] = best_of(ro);
                if (mode == fluidray::RenderMode::Opaque) opaque_cpu = R["ours"]["cpu_s"];
                R["over_opaque_cpu"] = bench::ratio(R["ours"]["cpu_s"], opaque_cpu);
                if (base) {
                    R["baseline"] = best_of(rb);
                    R["speedup_cpu"] = bench::ratio(R["baseline"]["cpu_s"], R["ours"]["cpu_s"]);
                }
                if (with_error) {
                    R["reference"] = cur.ask("render " + cam + " reference " + ref);
                    const fluidray::Image a = bench::read_raw(def, W, H),
                                          b = bench::read_raw(ref, W, H);
                    R["error"] = bench::error_json(fluidray::compare_depth(a, b, h_avg));
                    R["colour"] = bench::colour_json(a, b);
                }
                std::cerr << sc << " " << view << " " << R["mode"] << " " << size << ": "
                          << R["ours"]["cpu_s"] << " CPU-s\n";
                out.push_back(R);
            }
        }
    return out;
}

// Each round: every variant in a fresh worker, in turn.
nlohmann::json timesteps(const std::vector<std::pair<std::string, std::string>>& variants,
                         const std::string& sc, std::size_t particles, int threads, int repeat,
                         const std::string& size) {
    const auto [W, H] = bench::parse_size(size);
    std::map<std::string, std::vector<nlohmann::json>> runs;
    for (int r = 0; r < repeat; ++r)
        for (const auto& [label, exe] : variants) {
            const std::string quality = label == "low" ? "low" : "high";
            bench::Worker w(exe);
            runs[label].push_back(w.ask("timestep " + sc + " " + std::to_string(particles) + " " +
                                        std::to_string(threads) + " " + quality + " " +
                                        std::to_string(W) + " " + std::to_string(H)));
        }
    nlohmann::json out = {{"size", size}, {"view", "auto"}};
    for (auto& [label, rs] : runs) {
        // The round with the least end-to-end wall time, and every round's parts.
        std::size_t best = 0;
        for (std::size_t i = 0; i < rs.size(); ++i)
            if (rs[i]["total"]["wall_s"] < rs[best]["total"]["wall_s"]) best = i;
        nlohmann::json V = rs[best];
        V["runs"] = rs;
        out[label] = V;
    }
    return out;
}

int run(int argc, char** argv) {
    CLI::App app{"bench_render_targets: issue 10's figures beyond bench_render_floor's"};
    bool as_worker = false;
    std::vector<std::string> scenes{"splishsplash", "dam_break"};
    std::size_t particles = 586000;
    std::map<std::string, double> close_zoom = bench::default_close_zoom();
    int repeat = 3, threads = 2;
    double once_above = 5.0;
    std::string label, baseline, baseline_label, error_size = "960x540", timestep_size = "960x540";
    std::string out = bench::results_path("render_targets.json");
    app.add_flag("--worker", as_worker, "internal: serve measurements on stdin/stdout");
    app.add_option("--scenes", scenes)->check(CLI::IsMember({"splishsplash", "dam_break"}));
    app.add_option("--particles", particles, "dam break size");
    for (auto& [sc, zoom] : close_zoom)
        app.add_option("--close-zoom-" + sc, zoom, "close view: eye at this fraction of auto's");
    app.add_option("--repeat", repeat, "rounds of the renders and of the timesteps")
        ->check(CLI::Range(1, 100));
    app.add_option("--once-above", once_above, "a render whose first round takes more CPU s "
                                               "than this is not repeated");
    app.add_option("--threads", threads, "preprocess threads of the timestep")
        ->check(CLI::Range(1, 256));
    app.add_option("--label", label, "what is measured (its commit)");
    app.add_option("--baseline", baseline, "another build of bench_render_targets to compare");
    app.add_option("--baseline-label", baseline_label, "what the baseline is (its commit)");
    app.add_option("--error-size", error_size, "size of the renders compared with the reference");
    app.add_option("--timestep-size", timestep_size, "size of the timestep's first image");
    app.add_option("--out", out, "JSON output file ('' = none)");
    CLI11_PARSE(app, argc, argv);
    if (as_worker) return worker();

    bench::Session session;
    const std::string self = bench::self_exe();
    const bench::TempDir temp("render_targets");
    nlohmann::json j;
    j["benchmark"] = "render_targets";
    j["repeat"] = repeat;
    j["once_above_cpu_s"] = once_above;
    j["measured"] = label.empty() ? nlohmann::json(nullptr) : nlohmann::json(label);
    j["baseline"] = baseline.empty() ? nlohmann::json(nullptr)
                    : baseline_label.empty()
                        ? nlohmann::json(std::filesystem::path(baseline).filename())
                        : nlohmann::json(baseline_label);
    std::vector<std::pair<std::string, std::string>> variants{{"ours", self}, {"low", self}};
    if (!baseline.empty()) variants.emplace_back("baseline", baseline);
    j["scenes"] = nlohmann::json::array();
    for (const std::string& sc : scenes) {
        nlohmann::json S;
        S["scene"] = sc;
        {
            bench::Worker cur(self);
            std::unique_ptr<bench::Worker> base;
            if (!baseline.empty()) base = std::make_unique<bench::Worker>(baseline);
            S["model"] = cur.ask("load " + sc + " " + std::to_string(particles));
            if (base) base->ask("load " + sc + " " + std::to_string(particles));
            S["modes"] = modes(cur, base.get(), sc, close_zoom.at(sc), repeat, once_above,
                               error_size, S["model"]["h_avg"], temp.path());
        }
        S["timestep"] = timesteps(variants, sc, particles, threads, repeat, timestep_size);
        std::cerr << sc << " timestep: " << S["timestep"]["ours"]["total"]["wall_s"] << " s\n";
        // Memory in a process of its own: the timed rounds above are not slowed by its probes.
        const auto [W, H] = bench::parse_size(timestep_size);
        bench::Worker mem(self);
        S["memory"] = mem.ask("timestep " + sc + " " + std::to_string(particles) + " " +
                              std::to_string(threads) + " high " + std::to_string(W) + " " +
                              std::to_string(H) + " memory")["memory"];
        j["scenes"].push_back(S);
    }
    j["note"] = "CPU s = process CPU time of the worker during the call (est. idle 2-core wall = "
                "CPU / 2); renders: fastest of `repeat` rounds, one round when the first took "
                "more than once_above_cpu_s; timestep: the round with the least "
                "end-to-end wall time, each variant in a fresh process; memory: VmRSS/VmHWM "
                "deltas in a fresh process, the heap trimmed and VmHWM reset before each stage";
    j["machine"] = session.machine();
    // The work is done in the workers, all ended by now: their CPU time is the run's.
    const double workers_cpu = bench::children_cpu_s();
    j["machine"]["workers_cpu_s"] = workers_cpu;
    j["machine"]["benchmark_cpu_s"] = j["machine"]["benchmark_cpu_s"].get<double>() + workers_cpu;
    return bench::emit(j, out) ? 0 : 1;
}

} // namespace

int main(int argc, char** argv) {
    return bench::guarded("bench_render_targets", [&] { return run(argc, argv); });
}
