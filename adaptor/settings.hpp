// Settings: the C++ copy of a fluidray_config plus everything the setters change, shared by the
// full and the stub backend. Strings are copied so the solver's buffers can go away.
#pragma once
#include "fluidray/fluidray.h"
#include "fluidray/insitu.hpp"
#include "fluidray/render.hpp"
#include <cstdint>
#include <string>
#include <vector>

namespace fluidray::detail {

struct Settings {
    int32_t comm = FLUIDRAY_COMM_NONE; // Fortran communicator handle; -1 = no MPI
    int width = 1920;                  // pixels
    int height = 1080;                 // pixels
    RenderMode mode = RenderMode::Opaque;
    int threads = 0;          // OpenMP threads, 0 = default
    int every = 1;            // work on steps with step % every == 0
    bool write_images = true; // frame_%06d.png into out_dir (rank 0)
    bool write_stats = true;  // stats.jsonl into out_dir (rank 0)
    bool keep_image = false;  // render for fluidray_get_image without output
    std::string out_dir;      // "" = write nothing
    std::string color_by;     // "" = no colour mapping
    Colormap colormap = Colormap::Viridis;
    double range_min = 0.0, range_max = 1.0; // attribute units
    bool auto_range = true;
    bool camera_auto = true;
    Camera camera;                    // used when camera_auto is false
    Distribution distribution = Distribution::Auto;
    std::vector<TriangleMesh> meshes; // static geometry, copied
    uint64_t meshes_revision = 0;     // bumped on every change, so the scene is rebuilt

    // Whether a frame must be preprocessed and rendered at all.
    bool writes_images() const { return !out_dir.empty() && write_images; }
    bool writes_stats() const { return !out_dir.empty() && write_stats; }
    bool needs_render() const { return writes_images() || writes_stats() || keep_image; }
};

// The documented defaults of fluidray_config and fluidray_frame (struct_size = sizeof).
fluidray_config default_config();
fluidray_frame default_frame();

// Checks *config and copies it; throws Error(Stage::Adaptor) naming the offending field.
Settings settings_from_config(const fluidray_config& config);

// Individual checks shared by fluidray_config and the setters; `what` names the argument.
RenderMode checked_mode(int32_t mode, const char* what);
Colormap checked_colormap(int32_t colormap, const char* what);
Distribution checked_distribution(int32_t distribution, const char* what);
void check_image_size(int32_t width, int32_t height, const char* what_w, const char* what_h);
Camera checked_camera(const double eye[3], const double target[3], const double up[3],
                      double fov_deg, const char* prefix);
void check_range(double range_min, double range_max, const char* what_min, const char* what_max);
bool checked_flag(int32_t value, const char* what);

} // namespace fluidray::detail
