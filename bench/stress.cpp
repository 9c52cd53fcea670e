// stress.cpp — the stability grid of issue 11: preprocess() and the renderer on extreme frames
// (h over six decades, anisotropy at the k_r clamp, a frame 1e7 from the origin, coincident
// particles, a single particle, a flat sheet one particle thick). Per case: the counts, whether
// every kernel is finite and positive definite with finite positive coefficients and finite
// bounds, the preprocess time and the depth error against the reference renderer; or the
// fluidray::Error that refused the frame. Each case runs in a child process of its own (this
// program with --case) under a time limit, so a crash or a hang is recorded, not suffered.
#include "fluidray/error.hpp"
#include "render_common.hpp"
#include <CLI/CLI.hpp>
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <csignal>
#include <cstring>
#include <functional>
#include <poll.h>
#include <random>
#include <sys/resource.h>
#include <sys/wait.h>

namespace {

using fluidray::ParticleData;

// ---- the cases ------------------------------------------------------------------------------

struct Case {
    std::string name, what;
    std::function<ParticleData()> make;
    double size_scale = 1.0; // of --size per axis: 10 000 kernels on every ray cost the reference
};

void add(ParticleData& d, const Eigen::Vector3d& p, double h) {
    for (int a = 0; a < 3; ++a)
        d.position.push_back(p[a]);
    d.smoothing_length.push_back(h);
}

// A jittered (seeded, +-5 % of the spacing per axis, as the generated dam break) cubic block
// of n^3 particles at the paper's spacing 0.4 h.
ParticleData block(int n, double h, uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> J(-0.05, 0.05);
    ParticleData d;
    const double s = 0.4 * h;
    for (int z = 0; z < n; ++z)
        for (int y = 0; y < n; ++y)
            for (int x = 0; x < n; ++x)
                add(d, s * Eigen::Vector3d(x + J(rng), y + J(rng), z + J(rng)), h);
    return d;
}

// What a solver with adaptive resolution hands over: a bar graded along x whose spacing stays
// 0.4 h_k while h_k grows geometrically from 1e-3 to 1e3 over `layers` layers (ratio 1.10 per
// layer, so h changes by ~27 % within a particle's support); every layer an n x n square of
// the local spacing, so the bar flares into a horn 1e6 times wider at one end.
ParticleData graded_horn(int layers, int n) {
    ParticleData d;
    const double ratio = std::pow(1e6, 1.0 / (layers - 1));
    double x = 0.0, h = 1e-3;
    for (int k = 0; k < layers; ++k, h *= ratio) {
        if (k > 0) x += 0.4 * h / std::sqrt(ratio); // the geometric mean of the two spacings
        for (int b = 0; b < n; ++b)
            for (int a = 0; a < n; ++a)
                add(d,
                    Eigen::Vector3d(x, 0.4 * h * (a - 0.5 * (n - 1)),
                                    0.4 * h * (b - 0.5 * (n - 1))),
                    h);
    }
    return d;
}

// Seven separate 8^3 blocks with h = 1e-3, 1e-2, ..., 1e3 in a row: six decades in one frame
// without a graded transition (the hash grid's cell is h_avg ~ 160, the scaling fit spans them).
ParticleData decade_blocks() {
    ParticleData d;
    double x = 0.0;
    for (int k = 0; k <= 6; ++k) {
        const double h = 1e-3 * std::pow(10.0, k);
        const ParticleData b = block(8, h, 10 + k);
        for (std::size_t i = 0; i < b.count(); ++i)
            add(d,
                Eigen::Vector3d(b.position[3 * i] + x, b.position[3 * i + 1],
                                b.position[3 * i + 2]),
                h);
        x += 8 * 0.4 * h + 2 * h;
    }
    return d;
}

// An orthonormal frame (u, v, n) of a plane tilted off the axes, so that degeneracy is not
// the exact zeros of an axis-aligned lattice.
Eigen::Matrix3d tilted() {
    return Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
}

// `layers` layers of an n x n square lattice of spacing 0.4 h in a tilted (or the z = 0)
// plane, the layers 0.4 h apart; in-plane jitter of +-5 % (seeded) makes the neighbour counts
// straddle 20.
ParticleData sheet(int n, int layers, uint64_t seed, bool tilt = true) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> J(-0.05, 0.05);
    const Eigen::Matrix3d R = tilt ? tilted() : Eigen::Matrix3d::Identity();
    ParticleData d;
    for (int l = 0; l < layers; ++l)
        for (int b = 0; b < n; ++b)
            for (int a = 0; a < n; ++a)
                add(d, 0.4 * R * Eigen::Vector3d(a + J(rng), b + J(rng), l), 1.0);
    return d;
}

// A straight line of particles 0.05 h apart along a tilted direction: 40 neighbours within h,
// so not isolated, and a covariance of rank one.
ParticleData line(int count) {
    const Eigen::Vector3d dir = tilted().col(0);
    ParticleData d;
    for (int k = 0; k < count; ++k)
        add(d, 0.05 * k * dir, 1.0);
    return d;
}

ParticleData coincident(std::size_t count) {
    ParticleData d;
    for (std::size_t i = 0; i < count; ++i)
        add(d, Eigen::Vector3d(3, -2, 1), 1.0);
    return d;
}

// A normal 16^3 block with `extra` more particles at the position of particle `at`.
ParticleData block_with_duplicates(std::size_t at, int extra) {
    ParticleData d = block(16, 1.0, 3);
    const Eigen::Vector3d p(d.position[3 * at], d.position[3 * at + 1], d.position[3 * at + 2]);
    for (int k = 0; k < extra; ++k)
        add(d, p, 1.0);
    return d;
}

ParticleData single() {
    ParticleData d;
    add(d, Eigen::Vector3d(1, 2, 3), 0.5);
    d.velocity = {5, 0, 0};
    return d;
}

const Eigen::Vector3d kOffset(1e7, 1e7, 1e7);

// The generated dam break (20 000 particles, h = 1, kinds and velocities), optionally moved.
ParticleData dam_break(const Eigen::Vector3d& shift) {
    ParticleData d = fluidray::generate_dam_break(20000, 1);
    for (std::size_t i = 0; i < d.count(); ++i)
        for (int a = 0; a < 3; ++a)
            d.position[3 * i + a] += shift[a];
    return d;
}

std::vector<Case> cases() {
    return {
        {"control_block", "16^3 jittered block, h = 1 (the normal case, for comparison)",
         [] { return block(16, 1.0, 3); }},
        {"h_graded_six_decades", "graded horn, h = 1e-3 .. 1e3 over 145 layers of 12 x 12",
         [] { return graded_horn(145, 12); }},
        {"h_blocks_six_decades", "seven 8^3 blocks, h = 1e-3, 1e-2, .., 1e3",
         [] { return decade_blocks(); }},
        {"clamp_line", "line of 400 particles 0.05 h apart (rank-1 covariance)",
         [] { return line(400); }},
        {"clamp_sheet_two_layers", "tilted sheet two particles thick, 2 x 40 x 40",
         [] { return sheet(40, 2, 5); }},
        {"sheet_one_layer", "tilted flat sheet one particle thick, 60 x 60",
         [] { return sheet(60, 1, 4); }},
        {"sheet_one_layer_z0", "the same sheet in the plane z = 0 (exact zeros off the plane)",
         [] { return sheet(60, 1, 4, false); }},
        {"offset_1e7", "dam break 20 000 moved by (1e7, 1e7, 1e7); image against the unmoved one",
         [] { return dam_break(kOffset); }},
        {"coincident_10000", "10 000 particles at one point", [] { return coincident(10000); },
         0.5},
        {"coincident_in_block", "16^3 block + 10 more at its centre particle",
         [] { return block_with_duplicates(8 * 256 + 8 * 16 + 8, 10); }},
        {"coincident_on_surface", "16^3 block + 10 more at a face-centre particle",
         [] { return block_with_duplicates(8 * 256 + 8 * 16, 10); }},
        {"single_particle", "one particle, h = 0.5, velocity (5, 0, 0)", [] { return single(); }},
    };
}

// ---- the checks -----------------------------------------------------------------------------

// Every kernel of the model as the renderer needs it: G symmetric, finite, positive definite
// (its eigenvalues and a Cholesky of G^T G), coefficient finite in (0, 1], centre and bounds
// finite with lo <= hi; inner spheres finite with a positive radius. With the axis ratio of
// each ellipsoid against k_r, and its semi-axes in units of its particle's h.
nlohmann::json check_kernels(const fluidray::SurfaceModel& m, const ParticleData& d, double k_r) {
    std::size_t bad_g = 0, bad_coeff = 0, bad_bounds = 0, bad_centre = 0, at_clamp = 0,
                bad_inner = 0;
    double max_ratio = 0, min_axis = 1e300, max_axis = 0, min_coeff = 1e300, max_coeff = 0;
    std::size_t largest = 0;
    for (std::size_t i = 0; i < m.thick_count(); ++i) {
        const Eigen::Matrix3d G = m.G[i].cast<double>();
        bool ok = G.allFinite() && (G - G.transpose()).norm() <= 1e-6 * G.norm();
        if (ok) {
            const Eigen::Vector3d l =
                Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(G, Eigen::EigenvaluesOnly)
                    .eigenvalues(); // ascending
            const Eigen::LLT<Eigen::Matrix3d> llt(G.transpose() * G);
            ok = l(0) > 0 && llt.info() == Eigen::Success;
            if (ok) {
                const double h = d.smoothing_length[m.source_index[i]];
                const double ratio = l(2) / l(0);
                max_ratio = std::max(max_ratio, ratio);
                at_clamp += ratio >= k_r * (1 - 1e-3) ? 1 : 0;
                min_axis = std::min(min_axis, 1 / (l(2) * h));
                if (1 / (l(0) * h) > max_axis) max_axis = 1 / (l(0) * h), largest = i;
            }
        }
        bad_g += ok ? 0 : 1;
        const double c = m.coeff[i];
        bad_coeff += (std::isfinite(c) && c > 0 && c <= 1 + 1e-6) ? 0 : 1;
        if (std::isfinite(c))
            min_coeff = std::min(min_coeff, c), max_coeff = std::max(max_coeff, c);
        const fluidray::AABB& b = m.bounds[i];
        bad_bounds +=
            (b.lo.allFinite() && b.hi.allFinite() && (b.lo.array() <= b.hi.array()).all()) ? 0 : 1;
        bad_centre += m.centre[i].allFinite() ? 0 : 1;
    }
    for (std::size_t i = 0; i < m.inner_count(); ++i)
        bad_inner += (m.inner_centre[i].allFinite() && std::isfinite(m.inner_radius[i]) &&
                      m.inner_radius[i] > 0)
                         ? 0
                         : 1;
    const bool any = m.thick_count() > 0;
    const fluidray::AABB all = m.bounds_all();
    nlohmann::json big = nullptr; // the kernel with the longest axis, to find it again
    if (any) {
        const uint32_t src = m.source_index[largest];
        const Eigen::Vector3f ext = m.bounds[largest].hi - m.bounds[largest].lo;
        big = {
            {"particle", src},
            {"position", {d.position[3 * src], d.position[3 * src + 1], d.position[3 * src + 2]}},
            {"h", d.smoothing_length[src]},
            {"coefficient", m.coeff[largest]},
            {"bounds_extent", {ext.x(), ext.y(), ext.z()}}};
    }
    return {{"largest_kernel", big},
            {"sound", bad_g + bad_coeff + bad_bounds + bad_centre + bad_inner == 0},
            {"not_positive_definite", bad_g},
            {"bad_coefficient", bad_coeff},
            {"bad_bounds", bad_bounds},
            {"bad_centre", bad_centre},
            {"bad_inner_sphere", bad_inner},
            {"bounds_finite", all.lo.allFinite() && all.hi.allFinite()},
            {"max_axis_ratio", any ? nlohmann::json(max_ratio) : nlohmann::json(nullptr)},
            {"at_clamp", at_clamp},
            {"min_semi_axis_h", any ? nlohmann::json(min_axis) : nlohmann::json(nullptr)},
            {"max_semi_axis_h", any ? nlohmann::json(max_axis) : nlohmann::json(nullptr)},
            {"min_coefficient", any ? nlohmann::json(min_coeff) : nlohmann::json(nullptr)},
            {"max_coefficient", any ? nlohmann::json(max_coeff) : nlohmann::json(nullptr)}};
}

// The child's progress on stdout, one JSON line per step with the figures so far: the parent
// keeps the last one, so a crash or a hang is reported with the step it happened in and what
// was measured before it.
void progress(const std::string& step, const nlohmann::json& so_far) {
    std::cout << nlohmann::json{{"step", step}, {"so_far", so_far}}.dump() << std::endl;
}

fluidray::Image render(const fluidray::Scene& s, const fluidray::Camera& cam, int W, int H,
                       bool reference, double* cpu_s) {
    fluidray::RenderConfig rc;
    rc.width = W;
    rc.height = H;
    rc.reference = reference;
    const double c0 = bench::process_cpu_s();
    fluidray::Image img = fluidray::render(s, cam, rc);
    *cpu_s = bench::process_cpu_s() - c0;
    return img;
}

nlohmann::json depth_error(const fluidray::Image& a, const fluidray::Image& b, double h_avg) {
    const fluidray::DepthError e = fluidray::compare_depth(a, b, h_avg);
    return {{"median", e.median},
            {"p99", e.p99},
            {"max", e.max},
            {"mismatch_fraction", e.mismatch_fraction},
            {"both_hit", e.both_hit}};
}

// Pixels whose depth is bit for bit the same.
double identical_fraction(const fluidray::Image& a, const fluidray::Image& b) {
    std::size_t same = 0;
    for (std::size_t i = 0; i < a.depth.size(); ++i)
        same += std::memcmp(&a.depth[i], &b.depth[i], sizeof(float)) == 0 ? 1 : 0;
    return a.depth.empty() ? 0.0 : double(same) / double(a.depth.size());
}

// One case, in the child: preprocess, the checks, the default and the reference render.
nlohmann::json run_case(const Case& c, int W, int H) {
    nlohmann::json r = {{"name", c.name}, {"what", c.what}};
    progress("generate", r);
    const ParticleData d = c.make();
    const fluidray::ParticleFrame frame = d.frame();
    double h_min = 1e300, h_max = 0, h_sum = 0;
    for (double h : d.smoothing_length)
        h_min = std::min(h_min, h), h_max = std::max(h_max, h), h_sum += h;
    r["particles"] = d.count();
    r["h_min"] = h_min;
    r["h_max"] = h_max;
    const fluidray::PreprocessConfig pc;
    progress("preprocess", r);
    fluidray::SurfaceModel m;
    const double w0 = bench::wall_s(), c0 = bench::process_cpu_s();
    try {
        m = fluidray::preprocess(frame, pc);
    } catch (const fluidray::Error& e) {
        r["outcome"] = "refused";
        r["error"] = std::string(fluidray::stage_name(e.stage())) + ": " + e.message();
        return r;
    }
    r["preprocess_s"] = bench::wall_s() - w0;
    r["preprocess_cpu_s"] = bench::process_cpu_s() - c0;
    const fluidray::PreprocessStats& st = m.stats;
    r["thick"] = m.thick_count();
    r["inner"] = m.inner_count();
    r["isolated"] = st.isolated_particles;
    r["degenerate_kernels"] = st.degenerate_kernels;
    r["components"] = st.components;
    r["scaling_fit"] = fluidray::scaling_fit_name(st.scaling_fit);
    r["scaling_coeffs"] = st.scaling_coeffs;
    r["h_avg"] = m.h_avg;
    progress("check kernels", r);
    r["kernels"] = check_kernels(m, d, pc.k_r);

    progress("scene", r);
    const fluidray::Scene scene(m);
    const int w = std::max(16, int(W * c.size_scale)), h = std::max(9, int(H * c.size_scale));
    const fluidray::Camera cam = bench::auto_camera(m, double(w) / h);
    double def_cpu = 0, ref_cpu = 0;
    r["render"] = {{"size", std::to_string(w) + "x" + std::to_string(h)}};
    progress("render default", r);
    const fluidray::Image a = render(scene, cam, w, h, false, &def_cpu);
    r["render"]["cpu_s"] = def_cpu;
    r["render"]["coverage"] = bench::coverage(a);
    progress("render reference", r);
    const fluidray::Image b = render(scene, cam, w, h, true, &ref_cpu);
    r["render"]["reference_cpu_s"] = ref_cpu;
    r["render"]["reference_coverage"] = bench::coverage(b);
    r["render"]["error"] = depth_error(a, b, m.h_avg);

    if (c.name == "offset_1e7") {
        // The same frame unmoved, seen by the same camera unmoved: the model origin should make
        // the two images alike (depth is a distance, independent of the translation).
        progress("unmoved frame", r);
        const ParticleData d0 = dam_break(Eigen::Vector3d::Zero());
        const fluidray::SurfaceModel m0 = fluidray::preprocess(d0.frame(), pc);
        const fluidray::Scene s0(m0);
        fluidray::Camera cam0 = cam;
        cam0.eye -= kOffset;
        cam0.target -= kOffset;
        double cpu0 = 0;
        const fluidray::Image a0 = render(s0, cam0, w, h, false, &cpu0);
        double g_worst = 0;
        std::size_t g_differ = 0;
        const bool same_count = m0.thick_count() == m.thick_count();
        for (std::size_t i = 0; same_count && i < m.thick_count(); ++i) {
            const double rel = (m.G[i] - m0.G[i]).norm() / m0.G[i].norm();
            g_worst = std::max(g_worst, rel);
            g_differ += rel > 1e-6 ? 1 : 0;
        }
        r["against_unmoved"] = {{"same_thick_count", same_count},
                                {"same_inner_count", m0.inner_count() == m.inner_count()},
                                {"g_max_relative_difference",
                                 same_count ? nlohmann::json(g_worst) : nlohmann::json(nullptr)},
                                {"g_differing_over_1e-6", g_differ},
                                {"scaling_coeffs_unmoved", m0.stats.scaling_coeffs},
                                {"depth", depth_error(a, a0, m.h_avg)},
                                {"identical_depth_fraction", identical_fraction(a, a0)}};
    }
    r["outcome"] = "ok";
    return r;
}

int child(const std::string& name, int W, int H) {
    for (const Case& c : cases())
        if (c.name == name) {
            nlohmann::json r;
            try {
                r = run_case(c, W, H);
            } catch (const std::exception& e) { // after preprocess: a failure, not a refusal
                r = {{"name", name}, {"outcome", "failed"}, {"error", e.what()}};
            }
            std::cout << nlohmann::json{{"result", r}}.dump() << std::endl;
            return 0;
        }
    std::cerr << "bench_stress: unknown case '" << name << "'\n";
    return 2;
}

// ---- the driver: one child per case, with a time limit --------------------------------------

// Runs `exe --case name ...` and reads its JSON lines until it ends or `limit_s` passes (then
// it is killed). The result line, or what happened: the last step reached, and the signal or
// exit code.
nlohmann::json run_child(const std::string& exe, const std::string& name, int W, int H,
                         double limit_s) {
    int fd[2];
    if (pipe(fd) != 0) throw std::runtime_error("pipe failed");
    const std::string size = std::to_string(W) + "x" + std::to_string(H);
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error("fork failed");
    if (pid == 0) {
        dup2(fd[1], 1);
        close(fd[0]);
        close(fd[1]);
        execl(exe.c_str(), exe.c_str(), "--case", name.c_str(), "--size", size.c_str(),
              static_cast<char*>(nullptr));
        std::perror(exe.c_str());
        _exit(127);
    }
    close(fd[1]);
    const double w0 = bench::wall_s();
    std::string buf, last_step = "start";
    nlohmann::json result, so_far = {{"name", name}};
    bool timed_out = false;
    for (;;) {
        const double left = limit_s - (bench::wall_s() - w0);
        if (left <= 0) {
            timed_out = true;
            kill(pid, SIGKILL);
            break;
        }
        pollfd p{fd[0], POLLIN, 0};
        if (poll(&p, 1, int(std::min(left, 1.0) * 1000) + 1) <= 0) continue;
        char chunk[4096];
        const ssize_t n = read(fd[0], chunk, sizeof chunk);
        if (n <= 0) break; // the child closed its output: it ended
        buf.append(chunk, std::size_t(n));
        for (std::size_t eol; (eol = buf.find('\n')) != std::string::npos; buf.erase(0, eol + 1)) {
            const nlohmann::json j = nlohmann::json::parse(buf.substr(0, eol), nullptr, false);
            if (j.is_discarded()) continue;
            if (j.contains("step")) last_step = j["step"], so_far = j["so_far"];
            if (j.contains("result")) result = j["result"];
        }
    }
    close(fd[0]);
    int status = 0;
    waitpid(pid, &status, 0);
    const double wall = bench::wall_s() - w0;
    if (!result.is_null() && !timed_out && WIFEXITED(status) && WEXITSTATUS(status) == 0) {
        result["case_wall_s"] = wall;
        return result;
    }
    nlohmann::json r = so_far;
    r["last_step"] = last_step;
    r["case_wall_s"] = wall;
    if (timed_out) {
        r["outcome"] = "timeout";
        r["error"] =
            "no result within " + std::to_string(int(limit_s)) + " s, in '" + last_step + "'";
    } else if (WIFSIGNALED(status)) {
        r["outcome"] = "crashed";
        r["error"] =
            std::string("signal ") + strsignal(WTERMSIG(status)) + " in '" + last_step + "'";
    } else {
        r["outcome"] = "crashed";
        r["error"] = "exit code " + std::to_string(WEXITSTATUS(status)) + " in '" + last_step + "'";
    }
    return r;
}

int run(int argc, char** argv) {
    CLI::App app{"bench_stress: preprocess and render extreme frames, one child process each"};
    std::string one_case, size = "320x180", out = bench::results_path("stress.json");
    std::vector<std::string> only;
    double limit_s = 30;
    app.add_option("--case", one_case, "internal: run this case and print its JSON lines");
    app.add_option("--size", size, "image size WxH of the error measurement");
    app.add_option("--only", only, "run only these cases");
    app.add_option("--limit", limit_s, "seconds a case may take before it counts as hung");
    app.add_option("--out", out, "JSON output file ('' = none)");
    CLI11_PARSE(app, argc, argv);
    int W = 0, H = 0;
    if (std::sscanf(size.c_str(), "%dx%d", &W, &H) != 2 || W <= 0 || H <= 0)
        throw std::runtime_error("size '" + size + "' is not WxH");
    if (!one_case.empty()) return child(one_case, W, H);

    bench::Session session;
    const std::string exe = std::filesystem::read_symlink("/proc/self/exe").string();
    nlohmann::json j;
    j["benchmark"] = "stress";
    j["size"] = size;
    j["limit_s"] = limit_s;
    j["k_r"] = fluidray::PreprocessConfig{}.k_r;
    j["cases"] = nlohmann::json::array();
    for (const Case& c : cases()) {
        if (!only.empty() && std::find(only.begin(), only.end(), c.name) == only.end()) continue;
        nlohmann::json r = run_child(exe, c.name, W, H, limit_s);
        std::cerr << c.name << ": " << r["outcome"].get<std::string>()
                  << (r.contains("error") ? " (" + r["error"].get<std::string>() + ")" : "") << ", "
                  << r["case_wall_s"].get<double>() << " s\n";
        j["cases"].push_back(r);
    }
    j["note"] = "each case in a child process of its own; error = default render against the "
                "reference renderer, auto view, in units of h_avg; CPU s = process CPU time";
    j["machine"] = session.machine();
    // The cases ran in children, ended and waited for.
    j["machine"]["benchmark_cpu_s"] =
        j["machine"]["benchmark_cpu_s"].get<double>() + bench::children_cpu_s();
    return bench::emit(j, out) ? 0 : 1;
}

} // namespace

int main(int argc, char** argv) {
    return bench::guarded("bench_stress", [&] { return run(argc, argv); });
}
