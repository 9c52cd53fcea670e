// render_common.hpp — shared by the render benchmarks: the generated dam break through
// preprocess(), its camera, and JSON output to stdout and bench/results/.
#pragma once
#include "fluidray/generate.hpp"
#include "fluidray/preprocess.hpp"
#include "fluidray/render.hpp"
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <omp.h>
#include <string>

namespace bench {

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
    return {{"threads", omp_get_max_threads()}, {"cores", 2},
            {"cpu", "Intel Xeon (2 cores, ~2.6 GHz), shared"}};
}

} // namespace bench
