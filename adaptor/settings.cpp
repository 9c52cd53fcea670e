// Defaults and checks of fluidray_config and of the setters; every error names the field.
#include "settings.hpp"
#include "fluidray/error.hpp"
#include "fluidray/names.hpp"
#include "structs.hpp"
#include <Eigen/Geometry>
#include <cmath>
#include <sstream>

namespace fluidray::detail {

namespace {

[[noreturn]] void fail(const std::string& message) {
    throw Error(Stage::Adaptor, message);
}

// Largest image side accepted, in pixels: 16K, so that width * height * 4 stays far below 2^31.
constexpr int32_t max_image_side = 16384;

std::string vec_text(const double v[3]) {
    std::ostringstream s;
    s << "(" << v[0] << ", " << v[1] << ", " << v[2] << ")";
    return s.str();
}

// Longest serve_endpoint accepted: far beyond any real address, short enough for a message.
constexpr std::size_t max_endpoint_length = 1024;
// Most clients one server takes: each holds a frame in flight, so memory grows with them.
constexpr int32_t max_serve_clients = 1024;

// The server's settings; only the form is checked here, the server binds and reads the files
// (and refuses a non-loopback address without serve_allow_remote).
ServeSettings checked_serve(const fluidray_config& c) {
    ServeSettings s;
    if (c.serve_endpoint != nullptr) {
        const std::string e(c.serve_endpoint);
        if (e.size() > max_endpoint_length)
            fail("config->serve_endpoint is " + std::to_string(e.size()) +
                 " characters long, more than " + std::to_string(max_endpoint_length));
        if (e.rfind("tcp://", 0) != 0 && e.rfind("ipc://", 0) != 0)
            fail("config->serve_endpoint is '" + e +
                 "'; it must start with \"tcp://\" or \"ipc://\" (NULL = no server)");
        s.endpoint = e;
    }
    s.allow_remote = checked_flag(c.serve_allow_remote, "config->serve_allow_remote");
    if (c.serve_max_clients < 0 || c.serve_max_clients > max_serve_clients)
        fail("config->serve_max_clients is " + std::to_string(c.serve_max_clients) +
             "; it must be in 1.." + std::to_string(max_serve_clients) + " (0 = the default " +
             std::to_string(s.max_clients) + ")");
    if (c.serve_max_clients != 0) s.max_clients = c.serve_max_clients;
    const char* key = c.serve_secret_key_file;
    const char* allow = c.serve_allow_list_file;
    if ((key == nullptr) != (allow == nullptr))
        fail(std::string(key != nullptr ? "config->serve_secret_key_file is set but "
                                          "config->serve_allow_list_file is NULL"
                                        : "config->serve_allow_list_file is set but "
                                          "config->serve_secret_key_file is NULL") +
             "; CURVE needs both (or neither)");
    if (key != nullptr && key[0] == '\0')
        fail("config->serve_secret_key_file is empty; it names the key file (NULL = no CURVE)");
    if (allow != nullptr && allow[0] == '\0')
        fail("config->serve_allow_list_file is empty; it names the list (NULL = no CURVE)");
    if (key != nullptr) {
        s.secret_key_file = key;
        s.allow_list_file = allow;
    }
    if (!(c.serve_heartbeat_s >= 0.0 && c.serve_heartbeat_s <= 60.0))
        fail("config->serve_heartbeat_s is " + num_text(c.serve_heartbeat_s) +
             "; it must be in (0, 60] (0 = the default " + num_text(s.heartbeat_s) + " s)");
    if (c.serve_heartbeat_s != 0.0) s.heartbeat_s = c.serve_heartbeat_s;
    const double timeout = c.serve_timeout_s != 0.0 ? c.serve_timeout_s : s.timeout_s;
    if (!(timeout > s.heartbeat_s && timeout <= 3600.0))
        fail("config->serve_timeout_s is " + num_text(c.serve_timeout_s) +
             "; it must be above config->serve_heartbeat_s (" + num_text(s.heartbeat_s) +
             " s) and at most 3600 s (0 = the default " + num_text(s.timeout_s) + " s)");
    s.timeout_s = timeout;
    if (c.reduced_scale < 0 || c.reduced_scale > 8)
        fail("config->reduced_scale is " + std::to_string(c.reduced_scale) +
             "; it must be in 1..8 (0 = the default " + std::to_string(s.reduced_scale) + ")");
    if (c.reduced_scale != 0) s.reduced_scale = c.reduced_scale;
    return s;
}

} // namespace

void check_struct_size(uint32_t size, uint32_t first, const char* what, const char* init) {
    if (size == 0) fail(std::string(what) + " is 0: fill the struct with " + init + " first");
    if (size < first || size > FLUIDRAY_STRUCT_SIZE_MAX || size % 8 != 0)
        fail(std::string(what) + " is " + std::to_string(size) + ", not a struct size this ABI " +
             "accepts (" + std::to_string(first) + ".." + std::to_string(FLUIDRAY_STRUCT_SIZE_MAX) +
             " bytes, a multiple of 8): fill the " + "struct with " + init + " first");
}

fluidray_frame default_frame() {
    fluidray_frame f{};
    f.struct_size = static_cast<uint32_t>(sizeof f);
    f.solver_step_s = -1.0;
    return f;
}

fluidray_config default_config() {
    fluidray_config c{};
    c.struct_size = static_cast<uint32_t>(sizeof c);
    c.comm = FLUIDRAY_COMM_NONE;
    c.width = 1920;
    c.height = 1080;
    c.mode = FLUIDRAY_MODE_OPAQUE;
    c.threads = 0;
    c.every = 1;
    c.write_images = 1;
    c.write_stats = 1;
    c.keep_image = 0;
    c.colormap = FLUIDRAY_COLORMAP_VIRIDIS;
    c.distribution = FLUIDRAY_DISTRIBUTION_AUTO;
    c.out_dir = nullptr;
    c.color_by = nullptr;
    c.range_min = 0.0;
    c.range_max = 1.0;
    c.auto_range = 1;
    c.camera_auto = 1;
    c.eye[0] = 0.0, c.eye[1] = 0.0, c.eye[2] = 5.0;
    c.target[0] = 0.0, c.target[1] = 0.0, c.target[2] = 0.0;
    c.up[0] = 0.0, c.up[1] = 1.0, c.up[2] = 0.0;
    c.fov_deg = 45.0;
    // The live service's fields (API 0.3) are all 0 / NULL: no server, synchronous frames.
    return c;
}

RenderMode checked_mode(int32_t mode, const char* what) {
    if (mode < FLUIDRAY_MODE_OPAQUE || mode > FLUIDRAY_MODE_TRANSPARENT)
        fail(std::string(what) + " is " + std::to_string(mode) + ", not a fluidray_mode (" +
             value_list<RenderMode>() + ")");
    return static_cast<RenderMode>(mode);
}

Colormap checked_colormap(int32_t colormap, const char* what) {
    if (colormap < FLUIDRAY_COLORMAP_VIRIDIS || colormap > FLUIDRAY_COLORMAP_GREYSCALE)
        fail(std::string(what) + " is " + std::to_string(colormap) + ", not a fluidray_colormap (" +
             value_list<Colormap>() + ")");
    return static_cast<Colormap>(colormap);
}

Distribution checked_distribution(int32_t distribution, const char* what) {
    if (distribution < FLUIDRAY_DISTRIBUTION_AUTO || distribution > FLUIDRAY_DISTRIBUTION_GATHER)
        fail(std::string(what) + " is " + std::to_string(distribution) +
             ", not a fluidray_distribution (" + value_list<Distribution>() + ")");
    return static_cast<Distribution>(distribution);
}

void check_image_size(int32_t width, int32_t height, const char* what_w, const char* what_h) {
    if (width < 1 || width > max_image_side)
        fail(std::string(what_w) + " is " + std::to_string(width) + ", must be 1.." +
             std::to_string(max_image_side) + " pixels");
    if (height < 1 || height > max_image_side)
        fail(std::string(what_h) + " is " + std::to_string(height) + ", must be 1.." +
             std::to_string(max_image_side) + " pixels");
}

Camera checked_camera(const double eye[3], const double target[3], const double up[3],
                      double fov_deg, const char* prefix) {
    const std::string p(prefix);
    if (eye == nullptr) fail(p + "eye is NULL");
    if (target == nullptr) fail(p + "target is NULL");
    if (up == nullptr) fail(p + "up is NULL");
    for (int i = 0; i < 3; ++i) {
        if (!std::isfinite(eye[i])) fail(p + "eye " + vec_text(eye) + " is not finite");
        if (!std::isfinite(target[i])) fail(p + "target " + vec_text(target) + " is not finite");
        if (!std::isfinite(up[i])) fail(p + "up " + vec_text(up) + " is not finite");
    }
    Camera c;
    c.eye = {eye[0], eye[1], eye[2]};
    c.target = {target[0], target[1], target[2]};
    c.up = {up[0], up[1], up[2]};
    c.fov_deg = fov_deg;
    const Eigen::Vector3d view = c.target - c.eye;
    if (!(view.norm() > 0.0)) fail(p + "eye and " + p + "target coincide " + vec_text(eye));
    if (!(c.up.norm() > 0.0)) fail(p + "up is the zero vector");
    if (!(view.normalized().cross(c.up.normalized()).norm() > 1e-9))
        fail(p + "up " + vec_text(up) + " is parallel to the view direction");
    checked_fov(fov_deg, (p + "fov_deg").c_str());
    return c;
}

double checked_fov(double fov_deg, const char* what) {
    if (!(fov_deg > 0.0 && fov_deg < 180.0))
        fail(std::string(what) + " is " + std::to_string(fov_deg) +
             ", must be in (0, 180) degrees");
    return fov_deg;
}

void check_range(double range_min, double range_max, const char* what_min, const char* what_max) {
    if (!std::isfinite(range_min)) fail(std::string(what_min) + " is not finite");
    if (!std::isfinite(range_max)) fail(std::string(what_max) + " is not finite");
    if (!(range_min < range_max))
        fail(std::string(what_min) + " (" + std::to_string(range_min) + ") must be below " +
             what_max + " (" + std::to_string(range_max) + ")");
}

std::string num_text(double v) {
    std::ostringstream s;
    s << v;
    return s.str();
}

double checked_length(double value, const char* what, const char* unit) {
    if (!(value >= 0.0) || !std::isfinite(value))
        fail(std::string(what) + " is " + num_text(value) + ", must be finite and >= 0 (" + unit +
             "; 0 = unknown)");
    return value;
}

bool checked_flag(int32_t value, const char* what) {
    if (value != 0 && value != 1)
        fail(std::string(what) + " is " + std::to_string(value) + ", must be 0 or 1");
    return value == 1;
}

Settings settings_from_config(const fluidray_config& c) {
    Settings out;
    if (c.comm < 0 && c.comm != FLUIDRAY_COMM_NONE)
        fail("config->comm is " + std::to_string(c.comm) +
             ", not a Fortran communicator handle (MPI_Comm_c2f) nor FLUIDRAY_COMM_NONE (-1)");
    out.comm = c.comm;
    EngineSettings& s = out.engine;
    ViewSettings& v = s.view;
    check_image_size(c.width, c.height, "config->width", "config->height");
    v.width = c.width;
    v.height = c.height;
    v.mode = checked_mode(c.mode, "config->mode");
    if (c.threads < 0) fail("config->threads is " + std::to_string(c.threads) + ", must be >= 0");
    s.threads = c.threads;
    if (c.every < 1) fail("config->every is " + std::to_string(c.every) + ", must be >= 1");
    s.every = c.every;
    s.write_images = checked_flag(c.write_images, "config->write_images");
    s.write_stats = checked_flag(c.write_stats, "config->write_stats");
    s.keep_image = checked_flag(c.keep_image, "config->keep_image");
    v.colormap = checked_colormap(c.colormap, "config->colormap");
    s.distribution = checked_distribution(c.distribution, "config->distribution");
    if (c.out_dir != nullptr) s.out_dir = c.out_dir;
    if (c.color_by != nullptr) v.color_by = c.color_by;
    v.auto_range = checked_flag(c.auto_range, "config->auto_range");
    if (!v.auto_range)
        check_range(c.range_min, c.range_max, "config->range_min", "config->range_max");
    v.range_min = c.range_min;
    v.range_max = c.range_max;
    v.camera_auto = checked_flag(c.camera_auto, "config->camera_auto");
    // The automatic camera keeps the configured field of view, whatever explicit camera is set
    // later (fluidray_set_camera_auto goes back to exactly this).
    v.auto_fov_deg = checked_fov(c.fov_deg, "config->fov_deg");
    if (!v.camera_auto)
        v.camera = checked_camera(c.eye, c.target, c.up, c.fov_deg, "config->");
    else
        v.camera.fov_deg = c.fov_deg;
    if (!(c.tolerance >= 0.0) || !std::isfinite(c.tolerance))
        fail("config->tolerance is " + num_text(c.tolerance) +
             "; it must be finite and >= 0 (0 = the default settings)");
    s.tolerance = c.tolerance;
    out.serve = checked_serve(c);
    out.async = checked_flag(c.async, "config->async");
    return out;
}

} // namespace fluidray::detail
