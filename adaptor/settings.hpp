// Settings: a checked fluidray_config as the engine's EngineSettings plus the communicator,
// shared by the full and the stub backend; the setters change it. Strings are copied so the
// solver's buffers can go away. Every check names the C field or argument it rejects.
#pragma once
#include "fluidray/fluidray.h"
#include "fluidray/insitu.hpp"
#include "fluidray/render.hpp"
#include <cstdint>
#include <string>

namespace fluidray::detail {

// The frame server's part of fluidray_config (serve_*, reduced_scale), checked.
struct ServeSettings {
    std::string endpoint;  // "" = no server
    bool allow_remote = false;
    int max_clients = 64;
    std::string secret_key_file, allow_list_file; // both or neither
    double heartbeat_s = 1.0, timeout_s = 5.0;
    int reduced_scale = 2; // 1 = no reduced frame first
};

struct Settings {
    int32_t comm = FLUIDRAY_COMM_NONE; // Fortran communicator handle; -1 = no MPI
    bool async = false;                // fluidray_config::async
    EngineSettings engine;
    ServeSettings serve;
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
double checked_fov(double fov_deg, const char* what);
void check_range(double range_min, double range_max, const char* what_min, const char* what_max);
bool checked_flag(int32_t value, const char* what);
// A length or radius that may be unknown: finite and >= 0 (0 = unknown); `unit` for the message.
double checked_length(double value, const char* what, const char* unit);
// A double as a message shows it ("1e-13", not std::to_string's "0.000000").
std::string num_text(double v);

} // namespace fluidray::detail
