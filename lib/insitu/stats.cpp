// The one stats writer (nlohmann-json): common fields first, then the path's own section.
#include "fluidray/stats.hpp"
#include <nlohmann/json.hpp>

namespace fluidray {

namespace {

nlohmann::ordered_json vec_json(const Eigen::Vector3d& v) {
    return {v.x(), v.y(), v.z()};
}

void model_fields(nlohmann::ordered_json& j, const SurfaceModel& m) {
    const PreprocessStats& p = m.stats;
    j["particles"] = p.particles;
    j["thick_particles"] = p.thick_particles;
    j["inner_particles"] = p.inner_particles;
    j["boundary_particles"] = p.boundary_particles;
    j["isolated_particles"] = p.isolated_particles;
    j["components"] = p.components;
    j["degenerate_kernels"] = p.degenerate_kernels;
    j["kinds_from_solver"] = p.kinds_from_solver;
    j["neighbours_from_solver"] = p.neighbours_from_solver;
    j["h_avg"] = m.h_avg;
    j["iso"] = m.iso;
    nlohmann::ordered_json stages = nlohmann::ordered_json::object();
    for (const StageTime& t : p.stage_s)
        stages[t.name] = t.seconds;
    stages["total"] = p.total_s;
    j["preprocess_s"] = stages;
    j["scaling_fit"] = {{"name", scaling_fit_name(p.scaling_fit)}, {"coeffs", p.scaling_coeffs}};
}

void render_fields(nlohmann::ordered_json& j, const FrameStats& s) {
    const RenderStats& r = s.render;
    j["scene_s"] = s.scene_s;
    j["render_s"] = r.render_s;
    j["intersection"] = {{"step", r.settings.step},
                         {"bisection_iterations", r.settings.bisection_iterations},
                         {"offset_culling", r.settings.offset_culling},
                         {"precise", r.settings.precise}};
    j["rays"] = r.rays;
    j["secondary_rays"] = r.secondary_rays;
    j["kernels_gathered"] = r.kernels_gathered;
    j["samples"] = r.samples;
    j["full_pass_rays"] = r.full_pass_rays;
    j["kernels_per_ray_mean"] = r.kernels_per_ray_mean;
    j["samples_per_ray_mean"] = r.samples_per_ray_mean;
    j["width"] = s.width;
    j["height"] = s.height;
    j["mode"] = mode_name(s.mode);
    j["reference"] = s.reference;
    j["threads"] = s.threads;
    j["color_by"] = s.color_by;
    if (s.camera)
        j["camera"] = {{"eye", vec_json(s.camera->eye)},
                       {"target", vec_json(s.camera->target)},
                       {"up", vec_json(s.camera->up)},
                       {"fov_deg", s.camera->fov_deg}};
}

} // namespace

std::string stats_json(const FrameStats& s, int indent) {
    nlohmann::ordered_json j;
    if (s.in_situ) {
        j["step"] = s.in_situ->step;
        j["time"] = s.in_situ->time;
    }
    if (s.offline) j["input"] = s.offline->input;
    if (s.model != nullptr) model_fields(j, *s.model);
    render_fields(j, s);
    if (s.in_situ) {
        const FrameStats::InSitu& k = *s.in_situ;
        j["gather_s"] = k.gather_particles_s + k.gather_pixels_s;
        j["gather_particles_s"] = k.gather_particles_s;
        j["gather_pixels_s"] = k.gather_pixels_s;
        j["distribution"] = k.distribution;
        if (k.distribution == "halo") {
            j["halo_particles"] = k.halo_particles;
            j["halo"] = {{"solver_ghosts", k.solver_ghosts},
                         {"solver_rows", k.solver_rows},
                         {"bytes",
                          {{"particles", k.particle_bytes},
                           {"indices", k.index_bytes},
                           {"refresh", k.refresh_bytes}}}};
        }
        if (k.solver_step_s >= 0.0)
            j["solver_step_s"] = k.solver_step_s;
        else
            j["solver_step_s"] = nullptr;
        j["ranks"] = k.ranks;
        if (k.blocked_s >= 0.0)
            j["blocked_s"] = k.blocked_s;
        else
            j["blocked_s"] = nullptr;
        j["async"] = k.async;
        if (!k.image.empty())
            j["image"] = k.image;
        else
            j["image"] = nullptr;
    }
    if (s.offline) {
        const FrameStats::Offline& o = *s.offline;
        j["read_s"] = o.read_s;
        j["write_s"] = o.write_s;
        j["total_s"] = o.total_s;
        if (!o.out.empty()) j["out"] = o.out;
        if (!o.depth_out.empty()) j["depth_out"] = o.depth_out;
    }
    return j.dump(indent);
}

} // namespace fluidray
