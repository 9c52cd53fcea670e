// JSON formatting of the per-frame stats (nlohmann-json) and the append to stats.jsonl.
#include "stats_line.hpp"
#include "fluidray/error.hpp"
#include <cstdio>
#include <nlohmann/json.hpp>

namespace fluidray::detail {

std::string stats_line(const FrameStats& s) {
    nlohmann::json j;
    j["step"] = s.step;
    j["time"] = s.time;
    if (s.preprocess != nullptr) {
        const PreprocessStats& p = *s.preprocess;
        j["particles"] = p.particles;
        j["thick_particles"] = p.thick_particles;
        j["inner_particles"] = p.inner_particles;
        nlohmann::json stages = nlohmann::json::object();
        for (const StageTime& t : p.stage_s)
            stages[t.name] = t.seconds;
        stages["total"] = p.total_s;
        j["preprocess_s"] = stages;
        j["scaling_fit"] = scaling_fit_name(p.scaling_fit);
        j["kinds_from_solver"] = p.kinds_from_solver;
        j["neighbours_from_solver"] = p.neighbours_from_solver;
    }
    j["render_s"] = s.render.render_s;
    j["rays"] = s.render.rays;
    j["secondary_rays"] = s.render.secondary_rays;
    j["kernels_per_ray_mean"] = s.render.kernels_per_ray_mean;
    j["samples_per_ray_mean"] = s.render.samples_per_ray_mean;
    j["gather_s"] = s.gather_particles_s + s.gather_pixels_s;
    j["gather_particles_s"] = s.gather_particles_s;
    j["gather_pixels_s"] = s.gather_pixels_s;
    j["distribution"] = s.distribution;
    if (std::string(s.distribution) == "halo") j["halo_particles"] = s.halo_particles;
    if (s.solver_step_s >= 0.0)
        j["solver_step_s"] = s.solver_step_s;
    else
        j["solver_step_s"] = nullptr;
    j["ranks"] = s.ranks;
    j["width"] = s.width;
    j["height"] = s.height;
    j["mode"] = mode_name(s.mode);
    if (!s.image.empty())
        j["image"] = s.image;
    else
        j["image"] = nullptr;
    return j.dump();
}

void append_line(const std::string& path, const std::string& line) {
    std::FILE* f = std::fopen(path.c_str(), "ab");
    if (f == nullptr) throw Error(Stage::IO, "cannot open '" + path + "' for appending");
    const std::string text = line + "\n";
    const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
    const bool closed = std::fclose(f) == 0;
    if (!ok || !closed) throw Error(Stage::IO, "writing to '" + path + "' failed");
}

} // namespace fluidray::detail
