// peers.cpp — direct ray tracing against mesh pipelines, time to image against depth error
// (issue 11), on two frames read from files:
//   splishsplash  /work/shared/data/dambreak_splishsplash_t2.00.vtk (h = 5 * 0.008)
//   dam_break     h from the file, which is made (from /work/main) by
//                   build-peers/bin/fluidray-generate --scene dambreak --particles 586000
//                       --seed 1 --out build-peers/peers_frames/dam_break.vtk
// Pipelines, every point in a fresh process (this program with --point), timed from reading the
// frame to the image:
//   direct     preprocess + Scene + render: step x bisections x offset culling, and the
//              error-bounded mode's choices (RenderConfig::tolerance);
//   mc         the Yu & Turk baseline: the same phi sampled on an OpenVDB narrow band
//              (peers_grid.hpp), volumeToMesh, and the mesh ray traced by fluidray's Embree path
//              together with the inner spheres (fluidray's surface is the iso-surface united
//              with them, so only the kernel field is discretised);
//   mesh       every <name>.mesh.bin + <name>.json in --meshes (another program's
//              reconstruction: splashsurf, OpenVDB particles-to-level-set) ray traced alone; its
//              time is the JSON's time_s + Scene + render.
// Each image's depth is compared with fluidray's reference mode of the same frame and view
// (compare_depth, units of h_avg). --self-test checks the MC sampler on a small generated frame.
// bench/results/peers.json: `bench_peers --sizes 960x540` (the whole sweep) and, at 4K, per frame
// `bench_peers --frames F --sizes 3840x2160 --steps 0.1 0.4 --bisections 0 4 --tolerances 1e-1
// 1e-3 --meshes DIR` (DIR: the producers' meshes at 0.5 and 0.25 x the particle spacing),
// merged by `plot_peers.py --merge`, which draws the plots.
#include "peers_grid.hpp"
#include "render/scene.hpp"
#include "render_worker.hpp"
#include <CLI/CLI.hpp>
#include <random>
#include <sys/resource.h>

namespace {

// ---- one point, in a process of its own ------------------------------------------------------

double vm_kb(const char* key) {
    std::ifstream f("/proc/self/status");
    for (std::string line; std::getline(f, line);)
        if (line.rfind(key, 0) == 0) return std::stod(line.substr(std::strlen(key)));
    return 0;
}

template <class F> nlohmann::json timed_json(F&& f) {
    const bench::Sample t = bench::timed(f);
    return {{"wall_s", t.wall}, {"cpu_s", t.cpu}};
}

template <class V> double bytes_of(const V& v) { return double(v.capacity() * sizeof(v[0])); }

double model_bytes(const fluidray::SurfaceModel& m) {
    return bytes_of(m.centre) + bytes_of(m.G) + bytes_of(m.bounds) + bytes_of(m.coeff) +
           bytes_of(m.source_index) + bytes_of(m.attribute) + bytes_of(m.inner_centre) +
           bytes_of(m.inner_radius);
}

nlohmann::json camera_json(const fluidray::Camera& c) {
    auto v = [](const Eigen::Vector3d& x) { return std::vector<double>{x.x(), x.y(), x.z()}; };
    return {{"eye", v(c.eye)}, {"target", v(c.target)}, {"up", v(c.up)}, {"fov_deg", c.fov_deg}};
}

fluidray::Camera camera_from(const nlohmann::json& j) {
    auto v = [](const nlohmann::json& x) { return Eigen::Vector3d(x[0], x[1], x[2]); };
    fluidray::Camera c;
    c.eye = v(j["eye"]);
    c.target = v(j["target"]);
    c.up = v(j["up"]);
    c.fov_deg = j["fov_deg"];
    return c;
}

// The FRMESH1 format (little endian): "FRMESH1\n", uint64 vertices, uint64 triangles,
// float32 xyz per vertex (world units), uint32 three indices per triangle.
fluidray::TriangleMesh read_mesh(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    char magic[8];
    uint64_t nv = 0, nt = 0;
    f.read(magic, 8);
    f.read(reinterpret_cast<char*>(&nv), 8);
    f.read(reinterpret_cast<char*>(&nt), 8);
    if (!f || std::string(magic, 8) != "FRMESH1\n")
        throw std::runtime_error(path + ": not an FRMESH1 file");
    fluidray::TriangleMesh m;
    m.vertices.resize(nv);
    m.indices.resize(3 * nt);
    std::vector<float> xyz(3 * nv);
    f.read(reinterpret_cast<char*>(xyz.data()), std::streamsize(xyz.size() * 4));
    f.read(reinterpret_cast<char*>(m.indices.data()), std::streamsize(m.indices.size() * 4));
    if (!f) throw std::runtime_error(path + ": truncated");
    for (uint64_t i = 0; i < nv; ++i)
        m.vertices[i] = Eigen::Vector3f(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
    return m;
}

// Where the band search starts, units of h_avg (--top-spacing).
double g_top_spacing = 0.8;

// The MC mesh of the model's kernel field at spacing dx (model units), in world units.
fluidray::TriangleMesh mc_mesh(const fluidray::SurfaceModel& m, double dx, peers::FieldMesh& fm,
                               double top_spacing = 0) {
    fm = peers::mesh_field(m, dx, top_spacing > 0 ? top_spacing : g_top_spacing * m.h_avg);
    fluidray::TriangleMesh tm;
    tm.indices = std::move(fm.indices);
    tm.vertices.resize(fm.vertices.size());
    for (std::size_t i = 0; i < fm.vertices.size(); ++i)
        tm.vertices[i] = (m.origin + fm.vertices[i].cast<double>()).cast<float>();
    fm.vertices = {};
    return tm;
}

// The model without its kernels: only the inner spheres stay (fluidray's surface is the
// iso-surface united with them, so only the kernel field is discretised).
void drop_kernels(fluidray::SurfaceModel& m) {
    m.centre.clear();
    m.G.clear();
    m.bounds.clear();
    m.coeff.clear();
    m.source_index.clear();
    m.attribute.clear();
}

fluidray::SurfaceModel read_and_preprocess(const nlohmann::json& spec, nlohmann::json& stages,
                                           nlohmann::json& mem) {
    fluidray::ParticleData data;
    stages["read"] = timed_json([&] { data = fluidray::read_particles(spec["path"]); });
    const fluidray::ParticleFrame frame = data.frame(spec["constant_h"].get<double>());
    fluidray::SurfaceModel m;
    stages["preprocess"] =
        timed_json([&] { m = fluidray::preprocess(frame, fluidray::PreprocessConfig{}); });
    mem["frame_bytes"] = bytes_of(data.position) + bytes_of(data.velocity) +
                         bytes_of(data.smoothing_length) + bytes_of(data.kind);
    mem["model_bytes"] = model_bytes(m);
    return m;
}

// spec: frame, path, constant_h, pipeline, W, H, zoom or camera, depth_out, and the pipeline's
// settings. Prints one JSON line.
int point(const std::string& spec_text) {
    const double rss0 = 1024 * vm_kb("VmRSS:");
    const nlohmann::json spec = nlohmann::json::parse(spec_text);
    const std::string pipeline = spec["pipeline"];
    const int W = spec["W"], H = spec["H"];
    fluidray::RenderConfig cfg;
    cfg.width = W;
    cfg.height = H;
    nlohmann::json r, stages, mem;
    const double w0 = bench::wall_s(), c0 = bench::process_cpu_s();
    fluidray::SurfaceModel model;
    std::vector<fluidray::TriangleMesh> meshes;
    if (pipeline == "mesh") {
        meshes.resize(1);
        stages["read_mesh"] = timed_json([&] { meshes[0] = read_mesh(spec["mesh"]); });
        model.h_avg = spec["h_avg"];
    } else {
        model = read_and_preprocess(spec, stages, mem);
    }
    fluidray::Camera cam;
    if (spec.contains("camera"))
        cam = camera_from(spec["camera"]);
    else
        cam = bench::view_camera(model, spec["zoom"], W, H);
    const nlohmann::json& set = spec["setting"];
    if (pipeline == "reference") {
        cfg.reference = true;
    } else if (pipeline == "direct") {
        cfg.step = set["step"];
        cfg.bisection_iterations = set["bisections"];
        cfg.offset_culling = set["culling"].get<bool>() ? 0.5 : 0.0;
    } else if (pipeline == "mesh") {
        // The producer's mesh alone: nothing of fluidray's model.
    } else if (pipeline == "tolerance") {
        cfg.tolerance = set["tolerance"];
    } else if (pipeline == "mc") {
        const double dx = spec["spacing_rel"].get<double>() * spec["particle_spacing"].get<double>();
        peers::FieldMesh fm;
        meshes.resize(1);
        const bench::Sample t = bench::timed([&] { meshes[0] = mc_mesh(model, dx, fm); });
        stages["sample"] = {{"wall_s", fm.sample_s}};
        stages["mc"] = {{"wall_s", fm.mesh_s}};
        stages["sample_mc_cpu_s"] = t.cpu;
        nlohmann::json lv = nlohmann::json::array();
        for (const auto& l : fm.levels)
            lv.push_back({{"spacing", l.spacing}, {"nodes", l.nodes}, {"kept_cells", l.kept}});
        r["band_levels"] = lv;
        r["dropped_points"] = fm.dropped_points;
        mem["grid_bytes"] = fm.grid_bytes;
        mem["peak_level_grid_bytes"] = fm.peak_level_bytes;
        mem["kernel_bins_bytes"] = fm.bins_bytes;
        drop_kernels(model);
    } else {
        throw std::runtime_error("unknown pipeline '" + pipeline + "'");
    }
    for (auto& tm : meshes) {
        tm.colour = cfg.surface_colour;
        mem["mesh_bytes"] = bytes_of(tm.vertices) + bytes_of(tm.indices);
        r["triangles"] = tm.indices.size() / 3;
    }
    std::unique_ptr<fluidray::Scene> scene;
    stages["scene"] =
        timed_json([&] { scene = std::make_unique<fluidray::Scene>(model, meshes); });
    const fluidray::Scene::Impl& S = scene->impl();
    mem["scene_records_bytes"] = bytes_of(S.kernels) + bytes_of(S.kernel_bounds) + bytes_of(S.inner);
    fluidray::Image img;
    fluidray::RenderStats st;
    stages["render"] = timed_json([&] { img = fluidray::render(*scene, cam, cfg, &st); });
    r["total"] = {{"wall_s", bench::wall_s() - w0}, {"cpu_s", bench::process_cpu_s() - c0}};
    bench::write_raw(spec["depth_out"], img);
    r["stages"] = stages;
    r["camera"] = camera_json(cam);
    r["h_avg"] = model.h_avg;
    r["coverage"] = bench::coverage(img);
    r["used"] = {{"step", st.settings.step},
                 {"bisections", st.settings.bisection_iterations},
                 {"culling", st.settings.offset_culling},
                 {"double", st.settings.precise}};
    mem["rss_start_bytes"] = rss0;
    mem["peak_rss_bytes"] = 1024 * vm_kb("VmHWM:") - rss0;
    r["memory"] = mem;
    std::cout << r.dump() << std::endl;
    return 0;
}

// ---- the self-test -------------------------------------------------------------------------

// On a small generated dam break: the binned field against field_brute_force at random points
// near the kernels; the band (coarse to fine) against sampling every cell the kernels' AABBs
// meet at the fine spacing (the same triangles, give or take a few); and the MC image's p99
// depth error against the reference falling as the spacing halves.
int self_test_main(int W, int H, const std::vector<double>& spacings) {
    const fluidray::ParticleData data = fluidray::generate_dam_break(20000, 1);
    const fluidray::SurfaceModel m = fluidray::preprocess(data.frame(), fluidray::PreprocessConfig{});
    nlohmann::json j;
    bool ok = true;
    const peers::KernelBins bins(m, 0.5f * m.h_avg);
    std::mt19937 rng(1);
    double worst = 0;
    for (int k = 0; k < 400; ++k) {
        const std::size_t i = std::uniform_int_distribution<std::size_t>(0, m.thick_count() - 1)(rng);
        Eigen::Vector3f x;
        for (int a = 0; a < 3; ++a)
            x[a] = std::uniform_real_distribution<float>(m.bounds[i].lo[a], m.bounds[i].hi[a])(rng);
        const double fast = peers::field_at(m, bins, x);
        const double brute = fluidray::field_brute_force(m, x.cast<double>());
        worst = std::max(worst, std::abs(fast - brute) / std::max(1.0, brute));
    }
    j["field_max_rel_error"] = worst;
    ok &= worst < 1e-4; // float sums against double: measured ~1e-7

    const fluidray::Camera cam =
        bench::view_camera(m, bench::default_close_zoom().at("dam_break"), W, H);
    fluidray::RenderConfig rc;
    rc.width = W;
    rc.height = H;
    rc.reference = true;
    const fluidray::Image ref = fluidray::render(fluidray::Scene(m), cam, rc);
    rc.reference = false;
    fluidray::SurfaceModel inner = m;
    drop_kernels(inner);

    // At a quarter of the particle spacing, found from 0.8 h down against sampled everywhere.
    const double ps = 0.4 * m.h_avg;
    peers::FieldMesh fb, fd;
    const fluidray::TriangleMesh band = mc_mesh(m, 0.25 * ps, fb),
                                 dense = mc_mesh(m, 0.25 * ps, fd, 0.25 * ps);
    const fluidray::DepthError bd =
        fluidray::compare_depth(fluidray::render(fluidray::Scene(inner, {band}), cam, rc),
                                fluidray::render(fluidray::Scene(inner, {dense}), cam, rc), m.h_avg);
    j["band_triangles"] = band.indices.size() / 3;
    j["dense_triangles"] = dense.indices.size() / 3;
    j["band_against_dense"] = bench::error_json(bd);
    // Measured 332108 of 332280 triangles (hidden ones: the images are identical).
    ok &= band.indices.size() <= dense.indices.size() &&
          double(band.indices.size()) > 0.99 * double(dense.indices.size());
    ok &= bd.max == 0 && bd.mismatch_fraction == 0;

    // At the coarse spacings the error depends on how the grid meets the jittered lattice (p99
    // at 1, 0.5, 0.25 measured 0.29, 0.37, 0.059 h; at 1 x the spacing 0.30-1.44 h as the grid
    // shifts by 0, 1/4, 1/2 cell): the mismatch must fall at every halving, p99 overall.
    double last_mismatch = 1e300, first_p99 = 0, p99 = 0;
    j["mc"] = nlohmann::json::array();
    for (double rel : spacings) {
        peers::FieldMesh fm;
        const fluidray::TriangleMesh tm = mc_mesh(m, rel * ps, fm);
        const fluidray::Scene scene(inner, {tm});
        const fluidray::DepthError e =
            fluidray::compare_depth(fluidray::render(scene, cam, rc), ref, m.h_avg);
        nlohmann::json E = bench::error_json(e);
        E["spacing_rel"] = rel;
        E["dropped_points"] = fm.dropped_points;
        j["mc"].push_back(E);
        ok &= e.mismatch_fraction < last_mismatch;
        last_mismatch = e.mismatch_fraction;
        if (rel == spacings.front()) first_p99 = e.p99;
        p99 = e.p99;
    }
    ok &= p99 < 0.5 * first_p99;
    j["ok"] = ok;
    std::cout << j.dump(2) << std::endl;
    return ok ? 0 : 1;
}

// ---- the driver ------------------------------------------------------------------------------

// Runs `self --point spec` and returns its reply with the child's rusage (CPU of all its
// threads, ru_maxrss).
nlohmann::json run_point(const std::string& self, const nlohmann::json& spec) {
    int out[2];
    if (pipe(out) != 0) throw std::runtime_error("pipe failed");
    const std::string text = spec.dump();
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error("fork failed");
    if (pid == 0) {
        dup2(out[1], 1);
        close(out[0]);
        execl(self.c_str(), self.c_str(), "--point", text.c_str(), static_cast<char*>(nullptr));
        std::perror(self.c_str());
        _exit(127);
    }
    close(out[1]);
    std::string reply;
    char buf[4096];
    for (ssize_t n; (n = read(out[0], buf, sizeof buf)) > 0;)
        reply.append(buf, std::size_t(n));
    close(out[0]);
    int status = 0;
    rusage ru{};
    wait4(pid, &status, 0, &ru);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || reply.empty())
        throw std::runtime_error("point failed: " + text);
    nlohmann::json r = nlohmann::json::parse(reply);
    r["child"] = {{"cpu_s", double(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
                                1e-6 * double(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec)},
                  {"ru_maxrss_bytes", 1024.0 * double(ru.ru_maxrss)}};
    return r;
}

struct FrameSpec {
    std::string name, path;
    double constant_h = 0;       // 0: h from the file
    double particle_spacing = 0; // world units; 0: 0.4 h_avg
};

struct Sweep {
    std::vector<double> steps{0.05, 0.1, 0.2, 0.4};
    std::vector<int> bisections{0, 2, 4, 8};
    std::vector<double> tolerances{1e-1, 1e-2, 1e-3, 1e-4, 1e-5};
    std::vector<double> spacings{1.0, 0.5, 0.25, 0.125};
};

// Time to image of a point: its child's CPU / 2 (the estimate for 2 idle cores) and wall.
void add_time(nlohmann::json& P) {
    P["time_wall_s"] = P["total"]["wall_s"];
    P["time_cpu_s"] = P["child"]["cpu_s"];
    P["time_est_s"] = P["child"]["cpu_s"].get<double>() / 2;
}

// Per MC point: the cheapest direct point at least as accurate (p99) and whether it is faster.
nlohmann::json dominance(const nlohmann::json& points) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& m : points) {
        if (m["pipeline"] != "mc") continue;
        const double e = m["error"]["p99"], t = m["time_est_s"];
        const nlohmann::json* best = nullptr;
        for (const auto& d : points)
            if ((d["pipeline"] == "direct" || d["pipeline"] == "tolerance") &&
                d["error"]["p99"].get<double>() <= e &&
                (!best || d["time_est_s"] < (*best)["time_est_s"]))
                best = &d;
        nlohmann::json D = {{"mc_spacing_rel", m["spacing_rel"]}, {"mc_p99", e},
                            {"mc_time_est_s", t}};
        if (best) {
            D["direct_setting"] = (*best)["setting"];
            D["direct_p99"] = (*best)["error"]["p99"];
            D["direct_time_est_s"] = (*best)["time_est_s"];
            D["speedup"] = t / (*best)["time_est_s"].get<double>();
            D["direct_dominates"] = (*best)["time_est_s"].get<double>() <= t;
        } else {
            D["direct_dominates"] = false;
            D["why"] = "no direct setting reaches this p99";
        }
        out.push_back(D);
    }
    return out;
}

// The fastest point of each pipeline whose p99 is at most each level.
nlohmann::json best_at(const nlohmann::json& points) {
    nlohmann::json out = nlohmann::json::object();
    for (double level : {0.01, 0.1, 1.0}) {
        nlohmann::json L = nlohmann::json::object();
        for (const auto& p : points) {
            if (p["error"]["p99"].get<double>() > level ||
                p["error"]["mismatch_fraction"].get<double>() > 0.01)
                continue;
            const std::string key = p["pipeline"] == "mesh" ? p["producer"].get<std::string>()
                                    : p["pipeline"] == "tolerance" ? "direct"
                                                                   : p["pipeline"].get<std::string>();
            if (!L.contains(key) || p["time_est_s"] < L[key]["time_est_s"])
                L[key] = {{"time_est_s", p["time_est_s"]}, {"time_wall_s", p["time_wall_s"]},
                          {"p99", p["error"]["p99"]}, {"setting", p["setting"]},
                          {"peak_rss_bytes", p["memory"]["peak_rss_bytes"]}};
        }
        char key[16];
        std::snprintf(key, sizeof key, "%g", level);
        out[key] = L;
    }
    return out;
}

int run(int argc, char** argv) {
    CLI::App app{"bench_peers: direct ray tracing against mesh pipelines, time against error"};
    std::string point_spec, meshes_dir, dam_break, out = bench::results_path("peers.json");
    std::vector<std::string> frames{"splishsplash", "dam_break"};
    std::vector<std::string> sizes{"960x540", "3840x2160"};
    bool self_test = false, small_4k = false;
    const std::filesystem::path build =
        std::filesystem::path(bench::self_exe()).parent_path().parent_path();
    meshes_dir = (build / "peers_meshes").string();
    dam_break = (build / "peers_frames" / "dam_break.vtk").string();
    app.add_option("--point", point_spec, "internal: measure one point (JSON) and print it");
    app.add_flag("--self-test", self_test, "check the MC sampler on a small generated frame");
    app.add_option("--frames", frames)->check(CLI::IsMember({"splishsplash", "dam_break"}));
    app.add_option("--sizes", sizes);
    app.add_option("--meshes", meshes_dir, "directory of <name>.mesh.bin + <name>.json");
    app.add_option("--dam-break", dam_break, "the dam break frame (see the header comment)");
    app.add_flag("--small-4k", small_4k,
                 "4K: steps 0.1, 0.4, bisections 0, 4 and tolerances 1e-1, 1e-3, 1e-5 only");
    Sweep sweep;
    app.add_option("--steps", sweep.steps, "direct: sampling steps (h_avg)");
    app.add_option("--bisections", sweep.bisections, "direct: bisection counts");
    app.add_option("--tolerances", sweep.tolerances, "direct: error-bounded mode's tolerances");
    app.add_option("--spacings", sweep.spacings, "mc: grid spacings / particle spacing");
    app.add_option("--top-spacing", g_top_spacing, "mc: band search starts at this spacing (h_avg)");
    app.add_option("--out", out, "JSON output file ('' = none)");
    CLI11_PARSE(app, argc, argv);
    if (!point_spec.empty()) return point(point_spec);
    if (self_test) {
        const auto [W, H] = bench::parse_size(sizes.front());
        return self_test_main(W, H, sweep.spacings);
    }

    bench::Session session;
    const std::string self = bench::self_exe();
    const bench::TempDir temp("peers");
    const std::string shared =
        (std::filesystem::path(__FILE__).parent_path() / ".." / ".." / "shared" / "data" /
         "dambreak_splishsplash_t2.00.vtk")
            .lexically_normal()
            .string();
    std::map<std::string, FrameSpec> known = {
        {"splishsplash", {"splishsplash", shared, 5 * 0.008, 2 * 0.008}},
        {"dam_break", {"dam_break", dam_break, 0.0, 0.0}}};
    // The external meshes, by frame.
    std::map<std::string, std::vector<std::pair<std::string, nlohmann::json>>> external;
    if (std::filesystem::is_directory(meshes_dir))
        for (const auto& e : std::filesystem::directory_iterator(meshes_dir)) {
            const std::string p = e.path().string();
            const std::string suffix = ".mesh.bin";
            if (p.size() < suffix.size() || p.compare(p.size() - suffix.size(), suffix.size(), suffix))
                continue;
            const std::string json_path = p.substr(0, p.size() - suffix.size()) + ".json";
            std::ifstream f(json_path);
            if (!f) continue;
            // A producer writes a JSON without a mesh (or with "skipped") for a setting it
            // did not run.
            const nlohmann::json meta = nlohmann::json::parse(f, nullptr, false);
            if (meta.is_discarded() || !meta.contains("time_s") || !meta.contains("frame"))
                continue;
            external[meta["frame"]].emplace_back(p, meta);
        }
    for (auto& [k, v] : external)
        std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.first < b.first; });

    nlohmann::json j;
    j["benchmark"] = "peers";
    j["view"] = "close";
    j["frames"] = nlohmann::json::array();
    for (const std::string& fname : frames) {
        const FrameSpec& F = known.at(fname);
        if (!std::filesystem::exists(F.path))
            throw std::runtime_error(F.path + " does not exist (see the header comment of "
                                              "bench/peers.cpp)");
        nlohmann::json FJ = {{"frame", fname}, {"path", F.path}, {"sizes", nlohmann::json::array()}};
        for (const std::string& size : sizes) {
            const auto [W, H] = bench::parse_size(size);
            const bool big = W * H > 1000000;
            nlohmann::json base = {{"frame", fname}, {"path", F.path}, {"constant_h", F.constant_h},
                                   {"W", W}, {"H", H},
                                   {"zoom", bench::default_close_zoom().at(fname)}};
            const std::string ref_path = temp.path() + "/reference.f32";
            nlohmann::json rs = base;
            rs["pipeline"] = "reference";
            rs["setting"] = nlohmann::json::object();
            rs["depth_out"] = ref_path;
            nlohmann::json R = run_point(self, rs);
            const double h_avg = R["h_avg"];
            const fluidray::Image ref = bench::read_raw(ref_path, W, H);
            std::cerr << fname << " " << size << " reference: " << R["total"]["wall_s"] << " s\n";
            base["camera"] = R["camera"];
            base.erase("zoom");
            base["h_avg"] = h_avg;
            base["particle_spacing"] = F.particle_spacing > 0 ? F.particle_spacing : 0.4 * h_avg;
            base["depth_out"] = temp.path() + "/point.f32";

            std::vector<nlohmann::json> specs;
            auto add = [&](const std::string& pipeline, const nlohmann::json& setting) {
                nlohmann::json s = base;
                s["pipeline"] = pipeline;
                s["setting"] = setting;
                specs.push_back(s);
                return &specs.back();
            };
            for (double step : sweep.steps)
                for (int bis : sweep.bisections)
                    for (bool cull : {true, false}) {
                        if (big && small_4k &&
                            (!(step == 0.1 || step == 0.4) || !(bis == 0 || bis == 4)))
                            continue;
                        add("direct", {{"step", step}, {"bisections", bis}, {"culling", cull}});
                    }
            for (double t : sweep.tolerances)
                if (!(big && small_4k) || t == 1e-1 || t == 1e-3 || t == 1e-5)
                    add("tolerance", {{"tolerance", t}});
            for (double s : sweep.spacings)
                (*add("mc", {{"spacing_rel", s}}))["spacing_rel"] = s;
            for (const auto& [path, meta] : external[fname]) {
                nlohmann::json* s = add("mesh", meta["setting"]);
                (*s)["mesh"] = path;
                (*s)["producer"] = meta["pipeline"];
                (*s)["meta"] = meta;
            }
            nlohmann::json points = nlohmann::json::array();
            nlohmann::json failed = nlohmann::json::array();
            for (const nlohmann::json& s : specs) {
                nlohmann::json P;
                try {
                    P = run_point(self, s);
                } catch (const std::exception& e) {
                    // Another program's mesh can be unreadable (rewritten while we run): that
                    // point is left out and named; our own pipelines must not fail.
                    if (s["pipeline"] != "mesh") throw;
                    failed.push_back({{"mesh", s["mesh"]}, {"error", e.what()}});
                    std::cerr << "left out: " << s["mesh"] << "\n";
                    continue;
                }
                const fluidray::Image img = bench::read_raw(s["depth_out"], W, H);
                P["error"] = bench::error_json(fluidray::compare_depth(img, ref, h_avg));
                P["pipeline"] = s["pipeline"];
                P["setting"] = s["setting"];
                if (s.contains("spacing_rel")) P["spacing_rel"] = s["spacing_rel"];
                add_time(P);
                if (s["pipeline"] == "mesh") {
                    // The producer's read + reconstruction, then our Scene + render.
                    const nlohmann::json& meta = s["meta"];
                    P["producer"] = s["producer"];
                    P["spacing_rel"] = meta.value("spacing_rel", nlohmann::json(nullptr));
                    P["producer_stages"] = meta.value("stages", nlohmann::json::object());
                    const double sr_w = P["stages"]["scene"]["wall_s"].get<double>() +
                                        P["stages"]["render"]["wall_s"].get<double>();
                    const double sr_c = P["stages"]["scene"]["cpu_s"].get<double>() +
                                        P["stages"]["render"]["cpu_s"].get<double>();
                    P["time_wall_s"] = meta["time_s"].get<double>() + sr_w;
                    P["time_cpu_s"] = meta.value("cpu_s", meta["time_s"].get<double>() * 2) + sr_c;
                    P["time_est_s"] = P["time_cpu_s"].get<double>() / 2;
                    P["memory"]["peak_rss_bytes"] =
                        std::max(P["memory"]["peak_rss_bytes"].get<double>(),
                                 meta.value("peak_rss_bytes", 0.0));
                    P["memory"]["producer_peak_rss_bytes"] = meta.value("peak_rss_bytes", 0.0);
                }
                std::cerr << fname << " " << size << " " << s["pipeline"] << " "
                          << s["setting"].dump() << ": " << P["time_est_s"] << " s, p99 "
                          << P["error"]["p99"] << " h\n";
                points.push_back(P);
            }
            nlohmann::json SJ = {{"size", size}, {"h_avg", h_avg}, {"reference", R},
                                 {"points", points}, {"meshes_left_out", failed}};
            SJ["mc_against_direct"] = dominance(points);
            SJ["best_at_p99"] = best_at(points);
            FJ["sizes"].push_back(SJ);
        }
        j["frames"].push_back(FJ);
    }
    j["note"] = "time to image = read -> image of one fresh process per point; time_est_s = the "
                "child's CPU s / 2 (est. wall on 2 idle cores), time_wall_s its wall (under the "
                "recorded load); mesh: the producer's time_s/cpu_s + our Scene + render; "
                "peak_rss_bytes = the child's VmHWM minus its VmRSS at start; error: depth "
                "against the reference mode of the same frame and view, units of h_avg; "
                "best_at_p99 counts points with mismatch_fraction <= 0.01";
    j["machine"] = session.machine();
    j["machine"]["workers_cpu_s"] = bench::children_cpu_s();
    return bench::emit(j, out) ? 0 : 1;
}

} // namespace

int main(int argc, char** argv) {
    return bench::guarded("bench_peers", [&] { return run(argc, argv); });
}
