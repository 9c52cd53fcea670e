// render_common.hpp — shared by the render benchmarks: the generated dam break through
// preprocess() (built afresh in every run: no cached model), its camera and image coverage.
#pragma once
#include "bench_common.hpp"
#include "fluidray/generate.hpp"
#include "fluidray/preprocess.hpp"
#include "fluidray/render.hpp"
#include <cmath>
#include <string>

namespace bench {

// The dam break of `particles` particles (generate_dam_break, seed 1) preprocessed with the
// default config, carrying "speed" for colour mapping. The model is never cached on disk: a
// cache outlives the code that wrote it, and a model built by older preprocessing code would
// be rendered as if it were current. `info` receives what building it cost in this run.
inline fluidray::SurfaceModel dam_break_model(std::size_t particles, nlohmann::json* info = nullptr,
                                              uint64_t seed = 1) {
    const double w0 = wall_s(), c0 = process_cpu_s();
    const fluidray::ParticleData data = fluidray::generate_dam_break(particles, seed);
    const fluidray::ParticleFrame frame = data.frame();
    const double generate_s = wall_s() - w0;
    fluidray::PreprocessConfig pc;
    pc.attribute = "speed";
    const double c1 = process_cpu_s();
    fluidray::SurfaceModel m = fluidray::preprocess(frame, pc);
    if (info)
        *info = {{"generate_s", generate_s},
                 {"generate_cpu_s", c1 - c0},
                 {"preprocess_s", m.stats.total_s},
                 {"preprocess_cpu_s", process_cpu_s() - c1}};
    return m;
}

// The auto-framed oblique view of the model's bounds (what `--camera auto` shows).
inline fluidray::Camera auto_camera(const fluidray::SurfaceModel& m, double aspect) {
    const fluidray::AABB b = m.bounds_all();
    return fluidray::Camera::frame(m.origin + b.lo.cast<double>(), m.origin + b.hi.cast<double>(),
                                   aspect, 45.0);
}

// Share of the pixels whose primary ray hit the surface (finite depth).
inline double coverage(const fluidray::Image& img) {
    std::size_t hit = 0;
    for (float d : img.depth)
        hit += std::isfinite(d) ? 1 : 0;
    return img.depth.empty() ? 0.0 : double(hit) / double(img.depth.size());
}

} // namespace bench
