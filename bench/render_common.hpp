// render_common.hpp — shared by the render benchmarks: the generated dam break through
// preprocess(), its camera, and JSON output to stdout and bench/results/.
#pragma once
#include "fluidray/generate.hpp"
#include "fluidray/preprocess.hpp"
#include "fluidray/render.hpp"
#include <chrono>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <omp.h>
#include <string>

namespace bench {

// CPU seconds of the whole process (all threads): on a shared, oversubscribed machine the
// wall clock overstates the work; cpu_s / threads estimates the wall time on idle cores.
inline double process_cpu_s() {
    timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

inline double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The dam break of `particles` particles (generate_dam_break, seed 1) preprocessed with the
// default config, carrying "speed" for colour mapping.
inline fluidray::SurfaceModel dam_break_model(std::size_t particles, double* preprocess_s = nullptr,
                                              uint64_t seed = 1) {
    const fluidray::ParticleData data = fluidray::generate_dam_break(particles, seed);
    const fluidray::ParticleFrame frame = data.frame();
    fluidray::PreprocessConfig pc;
    pc.attribute = "speed";
    fluidray::SurfaceModel m = fluidray::preprocess(frame, pc);
    if (preprocess_s) *preprocess_s = m.stats.total_s;
    return m;
}

template <typename T> void write_vec(std::ofstream& f, const std::vector<T>& v) {
    const uint64_t n = v.size();
    f.write(reinterpret_cast<const char*>(&n), sizeof n);
    f.write(reinterpret_cast<const char*>(v.data()), std::streamsize(n * sizeof(T)));
}
template <typename T> bool read_vec(std::ifstream& f, std::vector<T>& v) {
    uint64_t n = 0;
    if (!f.read(reinterpret_cast<char*>(&n), sizeof n) || n > (1ull << 32)) return false;
    v.resize(n);
    return bool(f.read(reinterpret_cast<char*>(v.data()), std::streamsize(n * sizeof(T))));
}

// dam_break_model, cached as a raw dump under /tmp so that repeated benchmark runs skip the
// generator and preprocess(); preprocess_s is the time of the run that made the cache.
inline fluidray::SurfaceModel cached_dam_break_model(std::size_t particles,
                                                     double* preprocess_s = nullptr) {
    const std::string path =
        "/tmp/fluidray_bench_dambreak_v2_" + std::to_string(particles) + ".bin";
    fluidray::SurfaceModel m;
    {
        std::ifstream f(path, std::ios::binary);
        double pre = 0;
        if (f && f.read(reinterpret_cast<char*>(&pre), sizeof pre) &&
            f.read(reinterpret_cast<char*>(m.origin.data()), sizeof(double) * 3) &&
            f.read(reinterpret_cast<char*>(&m.h_avg), sizeof(float)) &&
            f.read(reinterpret_cast<char*>(&m.iso), sizeof(float)) && read_vec(f, m.centre) &&
            read_vec(f, m.G) && read_vec(f, m.bounds) && read_vec(f, m.coeff) &&
            read_vec(f, m.attribute) && read_vec(f, m.inner_centre) &&
            read_vec(f, m.inner_radius) &&
            f.read(reinterpret_cast<char*>(&m.stats.particles), sizeof(m.stats.particles))) {
            m.attribute_name = "speed";
            if (preprocess_s) *preprocess_s = pre;
            return m;
        }
    }
    double pre = 0;
    m = dam_break_model(particles, &pre);
    if (preprocess_s) *preprocess_s = pre;
    std::ofstream f(path, std::ios::binary);
    f.write(reinterpret_cast<const char*>(&pre), sizeof pre);
    f.write(reinterpret_cast<const char*>(m.origin.data()), sizeof(double) * 3);
    f.write(reinterpret_cast<const char*>(&m.h_avg), sizeof(float));
    f.write(reinterpret_cast<const char*>(&m.iso), sizeof(float));
    write_vec(f, m.centre);
    write_vec(f, m.G);
    write_vec(f, m.bounds);
    write_vec(f, m.coeff);
    write_vec(f, m.attribute);
    write_vec(f, m.inner_centre);
    write_vec(f, m.inner_radius);
    f.write(reinterpret_cast<const char*>(&m.stats.particles), sizeof(m.stats.particles));
    return m;
}

// The auto-framed oblique view of the model's bounds (what `--camera auto` shows).
inline fluidray::Camera auto_camera(const fluidray::SurfaceModel& m, double aspect) {
    const fluidray::AABB b = m.bounds_all();
    return fluidray::Camera::frame(m.origin + b.lo.cast<double>(), m.origin + b.hi.cast<double>(),
                                   aspect, 45.0);
}

inline std::string results_path(const std::string& name) {
    return (std::filesystem::path(__FILE__).parent_path() / "results" / name).string();
}

inline void emit(const nlohmann::json& j, const std::string& out) {
    const std::string text = j.dump(2);
    std::cout << text << std::endl;
    if (out.empty()) return;
    std::filesystem::create_directories(std::filesystem::path(out).parent_path());
    std::ofstream f(out);
    f << text << "\n";
}

inline nlohmann::json machine() {
    return {{"threads", omp_get_max_threads()},
            {"cores", 2},
            {"cpu", "Intel Xeon (2 cores, ~2.6 GHz), shared"}};
}

} // namespace bench
