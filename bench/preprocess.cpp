// Preprocessing benchmark: the paper's Dam Break size (586 000 particles, ~49 % thick) through
// preprocess(), a warm-up then the best of several runs, per-stage seconds as JSON.
#include "bench_common.hpp"
#include "fluidray/generate.hpp"
#include "fluidray/preprocess.hpp"
#include <CLI/CLI.hpp>
#include <cstdio>

namespace {

// FNV-1a over every array of the model: equal checksums mean a bit-identical model, which is
// how a speed-up of the stages shows it changed nothing.
uint64_t model_checksum(const fluidray::SurfaceModel& m) {
    uint64_t h = 0xcbf29ce484222325ull;
    auto add = [&h](const void* data, std::size_t bytes) {
        const auto* p = static_cast<const unsigned char*>(data);
        for (std::size_t k = 0; k < bytes; ++k)
            h = (h ^ p[k]) * 0x100000001b3ull;
    };
    auto vec = [&add](const auto& v) { add(v.data(), v.size() * sizeof(v[0])); };
    add(&m.h_avg, sizeof m.h_avg);
    vec(m.centre);
    vec(m.G);
    vec(m.bounds);
    vec(m.coeff);
    vec(m.source_index);
    vec(m.inner_centre);
    vec(m.inner_radius);
    vec(m.stats.scaling_coeffs);
    return h;
}
int run(int argc, char** argv) {
    bench::Session session;
    CLI::App app{"bench_preprocess: preprocess() on a generated dam break"};
    std::size_t particles = 586000;
    int runs = 3, threads = 0;
    uint64_t seed = 1;
    bool no_kinds = false;
    double h_variation = 0.0;
    std::string out = bench::results_path("preprocess.json");
    app.add_option("--particles", particles, "approximate particle count");
    app.add_option("--runs", runs, "timed runs after the warm-up (best is reported)")
        ->check(CLI::Range(1, 1000));
    app.add_option("--threads", threads, "OpenMP threads (0 = default)");
    app.add_option("--seed", seed, "generator seed");
    app.add_flag("--no-kinds", no_kinds, "omit kinds: classify from the neighbourhood");
    app.add_option("--h-variation", h_variation, "relative variation of h");
    app.add_option("--out", out, "JSON output file ('' = none)");
    CLI11_PARSE(app, argc, argv);

    fluidray::DamBreakOptions opt;
    opt.kinds = !no_kinds;
    opt.h_variation = h_variation;
    const fluidray::ParticleData data = fluidray::generate_dam_break(particles, seed, opt);
    const fluidray::ParticleFrame frame = data.frame();
    fluidray::PreprocessConfig config;
    config.threads = threads;

    fluidray::SurfaceModel best;
    double best_s = 1e300, best_cpu = 1e300;
    std::vector<double> totals, cpus;
    for (int r = 0; r <= runs; ++r) {
        const double c0 = bench::process_cpu_s();
        fluidray::SurfaceModel m = fluidray::preprocess(frame, config);
        const double cpu = bench::process_cpu_s() - c0;
        if (r == 0) continue; // warm-up: page faults, allocator, thread pool
        totals.push_back(m.stats.total_s);
        cpus.push_back(cpu);
        best_cpu = std::min(best_cpu, cpu);
        if (m.stats.total_s < best_s) {
            best_s = m.stats.total_s;
            best = std::move(m);
        }
    }

    const auto& st = best.stats;
    nlohmann::json j;
    j["benchmark"] = "preprocess";
    j["scene"] = opt.kinds ? "dam_break" : "dam_break_no_kinds";
    j["particles"] = st.particles;
    j["thick_particles"] = st.thick_particles;
    j["inner_particles"] = st.inner_particles;
    j["boundary_particles"] = st.boundary_particles;
    j["isolated_particles"] = st.isolated_particles;
    j["components"] = st.components;
    j["degenerate_kernels"] = st.degenerate_kernels;
    j["thick_fraction"] = st.particles ? double(st.thick_particles) / double(st.particles) : 0.0;
    j["threads"] = threads > 0 ? threads : omp_get_max_threads();
    j["scaling_fit"] = fluidray::scaling_fit_name(st.scaling_fit);
    char sum[17];
    std::snprintf(sum, sizeof sum, "%016llx", static_cast<unsigned long long>(model_checksum(best)));
    j["model_checksum"] = sum;
    j["total_s"] = st.total_s;
    j["cpu_s"] = best_cpu; // least CPU time of one run, all threads together
    j["runs_total_s"] = totals;
    j["runs_cpu_s"] = cpus;
    nlohmann::json stages = nlohmann::json::object();
    for (const auto& s : st.stage_s)
        stages[s.name] = s.seconds;
    j["preprocess_s"] = stages;
    j["target_s"] = 2.0;
    j["machine"] = session.machine();
    return bench::emit(j, out) ? 0 : 1;
}
} // namespace

int main(int argc, char** argv) {
    return bench::guarded("bench_preprocess", [&] { return run(argc, argv); });
}
