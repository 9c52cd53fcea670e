// The extern "C" entry points of fluidray.h, shared by libfluidray and libfluidray_stub: handle
// checks, argument checks and exception barriers; the work is done by the Backend.
#include "fluidray/fluidray.h"
#include "backend.hpp"
#include "fluidray/error.hpp"
#include "parallel/preprocess_mpi.hpp"
#include "settings.hpp"
#include "structs.hpp"
#include "views.hpp"
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <mutex>
#include <new>
#include <string>
#include <unordered_set>

// The object behind a fluidray_context handle.
struct fluidray_context_impl {
    std::recursive_mutex mutex; // one call at a time per context; the callback may call back in
    fluidray::detail::Settings settings;
    std::unique_ptr<fluidray::detail::Backend> backend;
    fluidray_error_function error_fn = nullptr;
    void* error_user = nullptr;
    std::string last_error; // kept until read
    std::string read_error; // what fluidray_get_last_error returned last; owns the pointer
    fluidray_status last_status = FLUIDRAY_SUCCESS; // of the last execute, render_again or wait
    int64_t frames_failed = 0;                      // those calls that failed
    int64_t last_failed_step = -1;                  // the frame the last failure was about
    int32_t last_failed_rank = -1;                  // the rank that failed first in it
    // The step of the last frame execute handed over (run, or started in the background): the
    // frame an error of wait or render_again, or a background error, is about.
    int64_t handed_step = -1;
    // The step a failing frame call is about, set by its body before the backend runs.
    int64_t failing_step = -1;
};

namespace {

// The one formatter of the C boundary: the status and message of the exception being handled
// (call inside a catch block only). Errors of the arguments (stages input and adaptor) name the
// C argument and need no stage; the others say which stage failed; an error agreed over several
// ranks says which rank failed first. Nothing is stripped: the parts are the Error's data.
fluidray_status current_error(std::string& message, int& rank) noexcept {
    using fluidray::Error;
    using fluidray::Stage;
    rank = -1;
    try {
        try {
            throw;
        } catch (const Error& e) {
            rank = e.rank();
            message.clear();
            if (e.rank() >= 0) message = "rank " + std::to_string(e.rank()) + ": ";
            if (e.stage() != Stage::Input && e.stage() != Stage::Adaptor)
                message += std::string(fluidray::stage_name(e.stage())) + ": ";
            message += e.message();
            return static_cast<fluidray_status>(e.code());
        } catch (const std::bad_alloc&) {
            message = "out of memory";
            return FLUIDRAY_ERROR_OUT_OF_MEMORY;
        } catch (const std::exception& e) {
            message = std::string("internal error: ") + e.what();
            return FLUIDRAY_ERROR_UNKNOWN;
        } catch (...) {
            message = "internal error: unknown exception";
            return FLUIDRAY_ERROR_UNKNOWN;
        }
    } catch (...) {
        // Building the message itself failed (out of memory).
        return FLUIDRAY_ERROR_OUT_OF_MEMORY;
    }
}

// Live handles, so that NULL, destroyed and garbage handles are rejected with a message.
std::mutex registry_mutex;
std::unordered_set<const fluidray_context_impl*>& registry() {
    static std::unordered_set<const fluidray_context_impl*> live;
    return live;
}
bool is_live(const fluidray_context_impl* ctx) {
    std::lock_guard<std::mutex> lock(registry_mutex);
    return registry().count(ctx) != 0;
}

// Errors of calls that have no (valid) context, per thread, kept until read.
thread_local std::string orphan_error;
thread_local std::string orphan_read;

fluidray_status record(fluidray_context ctx, fluidray_status status, const std::string& message) {
    if (ctx == nullptr) {
        try {
            orphan_error = message;
        } catch (...) {
        }
        return status;
    }
    try {
        ctx->last_error = message;
    } catch (...) {
    }
    if (ctx->error_fn != nullptr) {
        try {
            ctx->error_fn(ctx->error_user, status, message.c_str());
        } catch (...) {
            // A C++ callback that throws must not take the solver down either.
        }
    }
    return status;
}

int32_t this_rank(fluidray_context_impl& ctx) noexcept {
    try {
        return ctx.backend->info().rank;
    } catch (...) {
        return -1;
    }
}

// Frames execute has handed over so far: run, or started in the background (not skipped by
// `every`, nor because the background was busy).
int64_t frames_handed(const fluidray::detail::Backend& backend) {
    const fluidray_info i = backend.info();
    return i.frames_processed - i.frames_skipped;
}

// Runs body on a live context under its lock; every exception becomes a status and a message
// "<function>: <what went wrong>". ctx is checked first so a bad handle never gets dereferenced.
// Frame calls (execute, render_again, wait) also record their status for fluidray_get_info.
enum class Track { No, FrameCall };

template <class Body>
fluidray_status guarded(const char* function, fluidray_context ctx, Body&& body,
                        Track track = Track::No) noexcept {
    try {
        if (ctx == nullptr)
            return record(nullptr, FLUIDRAY_ERROR_INVALID_ARGUMENT,
                          std::string(function) + ": ctx is NULL");
        if (!is_live(ctx))
            return record(nullptr, FLUIDRAY_ERROR_INVALID_ARGUMENT,
                          std::string(function) +
                              ": ctx is not a live context (destroyed, or never created)");
    } catch (...) {
        return FLUIDRAY_ERROR_OUT_OF_MEMORY;
    }
    try {
        std::lock_guard<std::recursive_mutex> lock(ctx->mutex);
        fluidray_status status = FLUIDRAY_SUCCESS;
        std::string message;
        int failed_rank = -1;
        if (track == Track::FrameCall) ctx->failing_step = ctx->handed_step;
        try {
            body(*ctx);
        } catch (...) {
            status = current_error(message, failed_rank);
        }
        if (track == Track::FrameCall) {
            ctx->last_status = status;
            if (status != FLUIDRAY_SUCCESS) {
                ++ctx->frames_failed;
                ctx->last_failed_step = ctx->failing_step;
                // An error that went through no agreement is this rank's own.
                ctx->last_failed_rank = failed_rank >= 0 ? failed_rank : this_rank(*ctx);
            }
        }
        if (status == FLUIDRAY_SUCCESS) return status;
        return record(ctx, status, std::string(function) + ": " + message);
    } catch (...) {
        return FLUIDRAY_ERROR_UNKNOWN; // locking failed
    }
}

// For calls without a context: every exception becomes a status and a thread-local message.
template <class Body> fluidray_status guarded_free(const char* function, Body&& body) noexcept {
    try {
        body();
        return FLUIDRAY_SUCCESS;
    } catch (...) {
        std::string message;
        int rank;
        const fluidray_status status = current_error(message, rank);
        try {
            return record(nullptr, status, std::string(function) + ": " + message);
        } catch (...) {
            return status;
        }
    }
}

// The int a C caller passed for an enum parameter. C allows any int there, but loading an
// out-of-range value as the C++ enum type would be undefined behaviour, so copy the bits.
template <class Enum> int32_t raw_value(const Enum& e) noexcept {
    static_assert(sizeof(Enum) == sizeof(int32_t), "C enums are 32-bit on the supported ABIs");
    int32_t v;
    std::memcpy(&v, &e, sizeof v);
    return v;
}

[[noreturn]] void invalid(const std::string& message) {
    throw fluidray::Error(fluidray::Stage::Adaptor, message);
}

// The longest parameter name (fluidray_command.name holds it and its NUL) and description.
constexpr std::size_t max_parameter_name = sizeof(fluidray_command::name) - 1;
constexpr std::size_t max_parameter_description = 256;

// Checks the arguments of fluidray_declare_parameter. Names go into the protocol's JSON and
// into the solver's fixed-size command, so only a plain identifier alphabet is allowed.
void check_parameter(const char* name, double min, double max, double value,
                     const char* description) {
    const std::string rule = std::to_string(max_parameter_name) + " characters of [A-Za-z0-9_.-]";
    if (name == nullptr) invalid("name is NULL; it must be 1.." + rule);
    const std::size_t length = std::strlen(name);
    if (length == 0 || length > max_parameter_name)
        invalid("name is " + std::to_string(length) + " characters long; it must be 1.." + rule);
    for (std::size_t i = 0; i < length; ++i) {
        const char ch = name[i];
        // Spelled out rather than std::isalnum, which follows the solver's locale.
        const bool plain = (ch >= 'A' && ch <= 'Z') || (ch >= 'a' && ch <= 'z') ||
                           (ch >= '0' && ch <= '9') || ch == '_' || ch == '.' || ch == '-';
        if (!plain)
            invalid("name '" + std::string(name) +
                    "' has a character other than [A-Za-z0-9_.-] at index " + std::to_string(i));
    }
    fluidray::detail::check_range(min, max, "min", "max");
    if (!std::isfinite(value)) invalid("value is not finite");
    if (value < min || value > max)
        invalid("value " + std::to_string(value) + " is outside [min, max] = [" +
                std::to_string(min) + ", " + std::to_string(max) + "]");
    if (description != nullptr && std::strlen(description) > max_parameter_description)
        invalid("description is " + std::to_string(std::strlen(description)) +
                " characters long, more than " + std::to_string(max_parameter_description));
}

} // namespace

extern "C" {

FLUIDRAY_API const char* fluidray_version_string(void) {
    return fluidray::detail::is_stub_backend() ? FLUIDRAY_API_VERSION_STRING " (stub)"
                                               : FLUIDRAY_API_VERSION_STRING;
}

FLUIDRAY_API void fluidray_api_version(int32_t* major, int32_t* minor, int32_t* patch) {
    if (major != nullptr) *major = FLUIDRAY_API_VERSION_MAJOR;
    if (minor != nullptr) *minor = FLUIDRAY_API_VERSION_MINOR;
    if (patch != nullptr) *patch = FLUIDRAY_API_VERSION_PATCH;
}

FLUIDRAY_API int32_t fluidray_abi_version(void) {
    return FLUIDRAY_ABI_VERSION;
}

FLUIDRAY_API const char* fluidray_status_string(fluidray_status status) {
    switch (raw_value(status)) {
    case FLUIDRAY_SUCCESS:
        return "FLUIDRAY_SUCCESS";
    case FLUIDRAY_ERROR_INVALID_ARGUMENT:
        return "FLUIDRAY_ERROR_INVALID_ARGUMENT";
    case FLUIDRAY_ERROR_INVALID_OPERATION:
        return "FLUIDRAY_ERROR_INVALID_OPERATION";
    case FLUIDRAY_ERROR_OUT_OF_MEMORY:
        return "FLUIDRAY_ERROR_OUT_OF_MEMORY";
    case FLUIDRAY_ERROR_PREPROCESS:
        return "FLUIDRAY_ERROR_PREPROCESS";
    case FLUIDRAY_ERROR_RENDER:
        return "FLUIDRAY_ERROR_RENDER";
    case FLUIDRAY_ERROR_IO:
        return "FLUIDRAY_ERROR_IO";
    case FLUIDRAY_ERROR_MPI:
        return "FLUIDRAY_ERROR_MPI";
    case FLUIDRAY_ERROR_UNSUPPORTED:
        return "FLUIDRAY_ERROR_UNSUPPORTED";
    case FLUIDRAY_ERROR_UNKNOWN:
        return "FLUIDRAY_ERROR_UNKNOWN";
    }
    return "FLUIDRAY_STATUS_INVALID";
}

FLUIDRAY_API fluidray_status fluidray_config_init_sized(fluidray_config* config,
                                                        uint32_t struct_size) {
    return guarded_free("fluidray_config_init", [&] {
        if (config == nullptr) invalid("config is NULL");
        fluidray::detail::write_struct(config, struct_size, fluidray::detail::default_config(),
                                       fluidray::detail::config_size_v2, "struct_size",
                                       "fluidray_config_init");
    });
}

FLUIDRAY_API fluidray_status fluidray_frame_init_sized(fluidray_frame* frame,
                                                       uint32_t struct_size) {
    return guarded_free("fluidray_frame_init", [&] {
        if (frame == nullptr) invalid("frame is NULL");
        fluidray::detail::write_struct(frame, struct_size, fluidray::detail::default_frame(),
                                       fluidray::detail::frame_size_v2, "struct_size",
                                       "fluidray_frame_init");
    });
}

FLUIDRAY_API fluidray_status fluidray_context_create(const fluidray_config* config,
                                                     fluidray_context* out) {
    return guarded_free("fluidray_context_create", [&] {
        if (out == nullptr) invalid("out is NULL");
        *out = nullptr;
        if (config == nullptr) invalid("config is NULL");
        auto ctx = std::make_unique<fluidray_context_impl>();
        ctx->settings = fluidray::detail::settings_from_config(fluidray::detail::read_struct(
            config, fluidray::detail::default_config(), fluidray::detail::config_size_v2,
            "config->struct_size", "fluidray_config_init"));
        ctx->backend = fluidray::detail::make_backend(ctx->settings);
        {
            std::lock_guard<std::mutex> lock(registry_mutex);
            registry().insert(ctx.get());
        }
        *out = ctx.release();
    });
}

FLUIDRAY_API fluidray_status fluidray_context_destroy(fluidray_context ctx) {
    const fluidray_status status = guarded("fluidray_context_destroy", ctx, [&](auto&) {
        std::lock_guard<std::mutex> lock(registry_mutex);
        registry().erase(ctx);
    });
    if (status == FLUIDRAY_SUCCESS) {
        try {
            delete ctx; // collective teardown happens in the backend's destructor
        } catch (...) {
            return record(nullptr, FLUIDRAY_ERROR_UNKNOWN,
                          "fluidray_context_destroy: internal error while destroying");
        }
    }
    return status;
}

FLUIDRAY_API const char* fluidray_get_last_error(fluidray_context ctx) {
    try {
        if (ctx != nullptr && is_live(ctx)) {
            std::lock_guard<std::recursive_mutex> lock(ctx->mutex);
            ctx->read_error.swap(ctx->last_error);
            ctx->last_error.clear();
            return ctx->read_error.c_str();
        }
        orphan_read.swap(orphan_error);
        orphan_error.clear();
        return orphan_read.c_str();
    } catch (...) {
        return "";
    }
}

FLUIDRAY_API fluidray_status fluidray_set_error_callback(fluidray_context ctx,
                                                         fluidray_error_function fn,
                                                         void* user_ptr) {
    return guarded("fluidray_set_error_callback", ctx, [&](fluidray_context_impl& c) {
        c.error_fn = fn;
        c.error_user = user_ptr;
    });
}

FLUIDRAY_API fluidray_status fluidray_execute(fluidray_context ctx, const fluidray_frame* frame) {
    return guarded(
        "fluidray_execute", ctx,
        [&](fluidray_context_impl& c) {
            c.failing_step = -1; // no readable frame, no step
            if (frame == nullptr) invalid("frame is NULL");
            const fluidray_frame known = fluidray::detail::read_struct(
                frame, fluidray::detail::default_frame(), fluidray::detail::frame_size_v2,
                "frame->struct_size", "fluidray_frame_init");
            c.failing_step = known.step;
            const int64_t before = frames_handed(*c.backend);
            try {
                c.backend->execute(known);
            } catch (...) {
                // Asynchronous: an error thrown after this frame was handed over is the
                // previous frame's, from the background.
                if (frames_handed(*c.backend) > before) {
                    c.failing_step = c.handed_step;
                    c.handed_step = known.step;
                }
                throw;
            }
            if (frames_handed(*c.backend) > before) c.handed_step = known.step;
        },
        Track::FrameCall);
}

FLUIDRAY_API fluidray_status fluidray_render_again(fluidray_context ctx) {
    return guarded(
        "fluidray_render_again", ctx, [&](fluidray_context_impl& c) { c.backend->render_again(); },
        Track::FrameCall);
}

FLUIDRAY_API fluidray_status fluidray_get_image(fluidray_context ctx, const uint8_t** rgba,
                                                int32_t* width, int32_t* height) {
    return guarded("fluidray_get_image", ctx, [&](fluidray_context_impl& c) {
        if (rgba == nullptr) invalid("rgba is NULL");
        *rgba = nullptr;
        if (width == nullptr) invalid("width is NULL");
        if (height == nullptr) invalid("height is NULL");
        *width = 0;
        *height = 0;
        c.backend->image(rgba, width, height);
    });
}

FLUIDRAY_API fluidray_status fluidray_write_image(fluidray_context ctx, const char* path) {
    return guarded("fluidray_write_image", ctx, [&](fluidray_context_impl& c) {
        if (path == nullptr || path[0] == '\0') invalid("path is NULL or empty");
        c.backend->write_image(path);
    });
}

FLUIDRAY_API fluidray_status fluidray_get_info_sized(fluidray_context ctx, fluidray_info* info,
                                                     uint32_t struct_size) {
    return guarded("fluidray_get_info", ctx, [&](fluidray_context_impl& c) {
        if (info == nullptr) invalid("info is NULL");
        fluidray_info current = c.backend->info();
        current.last_status = c.last_status;
        current.frames_failed = c.frames_failed;
        current.last_failed_step = c.last_failed_step;
        current.last_failed_rank = c.last_failed_rank;
        fluidray::detail::write_struct(info, struct_size, current, fluidray::detail::info_size_v2,
                                       "struct_size", "fluidray_get_info");
    });
}

FLUIDRAY_API fluidray_status fluidray_set_camera(fluidray_context ctx, const double eye[3],
                                                 const double target[3], const double up[3],
                                                 double fov_deg) {
    return guarded("fluidray_set_camera", ctx, [&](fluidray_context_impl& c) {
        c.settings.engine.view.camera =
            fluidray::detail::checked_camera(eye, target, up, fov_deg, "");
        c.settings.engine.view.camera_auto = false;
    });
}

FLUIDRAY_API fluidray_status fluidray_set_camera_auto(fluidray_context ctx) {
    return guarded("fluidray_set_camera_auto", ctx,
                   [&](fluidray_context_impl& c) { c.settings.engine.view.camera_auto = true; });
}

FLUIDRAY_API fluidray_status fluidray_set_mode(fluidray_context ctx, fluidray_mode mode) {
    return guarded("fluidray_set_mode", ctx, [&](fluidray_context_impl& c) {
        c.settings.engine.view.mode = fluidray::detail::checked_mode(raw_value(mode), "mode");
    });
}

FLUIDRAY_API fluidray_status fluidray_set_image_size(fluidray_context ctx, int32_t width,
                                                     int32_t height) {
    return guarded("fluidray_set_image_size", ctx, [&](fluidray_context_impl& c) {
        fluidray::detail::check_image_size(width, height, "width", "height");
        c.settings.engine.view.width = width;
        c.settings.engine.view.height = height;
    });
}

FLUIDRAY_API fluidray_status fluidray_set_color_map(fluidray_context ctx, const char* name,
                                                    fluidray_colormap colormap, double range_min,
                                                    double range_max, int32_t auto_range) {
    return guarded("fluidray_set_color_map", ctx, [&](fluidray_context_impl& c) {
        const auto map = fluidray::detail::checked_colormap(raw_value(colormap), "colormap");
        const bool automatic = fluidray::detail::checked_flag(auto_range, "auto_range");
        if (!automatic)
            fluidray::detail::check_range(range_min, range_max, "range_min", "range_max");
        fluidray::ViewSettings& v = c.settings.engine.view;
        v.color_by = name != nullptr ? name : "";
        v.colormap = map;
        v.auto_range = automatic;
        v.range_min = range_min;
        v.range_max = range_max;
    });
}

FLUIDRAY_API fluidray_status fluidray_set_keep_image(fluidray_context ctx, int32_t keep) {
    return guarded("fluidray_set_keep_image", ctx, [&](fluidray_context_impl& c) {
        c.settings.engine.keep_image = fluidray::detail::checked_flag(keep, "keep");
    });
}

FLUIDRAY_API fluidray_status fluidray_set_output(fluidray_context ctx, const char* out_dir,
                                                 int32_t write_images, int32_t write_stats) {
    return guarded("fluidray_set_output", ctx, [&](fluidray_context_impl& c) {
        const bool images = fluidray::detail::checked_flag(write_images, "write_images");
        const bool stats = fluidray::detail::checked_flag(write_stats, "write_stats");
        c.settings.engine.out_dir = out_dir != nullptr ? out_dir : "";
        c.settings.engine.write_images = images;
        c.settings.engine.write_stats = stats;
    });
}

FLUIDRAY_API fluidray_status fluidray_add_triangles(fluidray_context ctx,
                                                    const fluidray_array* vertices,
                                                    int64_t vertex_count,
                                                    const fluidray_array* indices,
                                                    int64_t triangle_count, const float rgb[3]) {
    return guarded("fluidray_add_triangles", ctx, [&](fluidray_context_impl& c) {
        c.settings.engine.meshes.push_back(fluidray::detail::triangles_from_arrays(
            vertices, vertex_count, indices, triangle_count, rgb));
        ++c.settings.engine.meshes_revision;
    });
}

FLUIDRAY_API fluidray_status fluidray_clear_triangles(fluidray_context ctx) {
    return guarded("fluidray_clear_triangles", ctx, [&](fluidray_context_impl& c) {
        c.settings.engine.meshes.clear();
        ++c.settings.engine.meshes_revision;
    });
}

FLUIDRAY_API fluidray_status fluidray_set_distribution(fluidray_context ctx,
                                                       fluidray_distribution distribution) {
    return guarded("fluidray_set_distribution", ctx, [&](fluidray_context_impl& c) {
        c.settings.engine.distribution =
            fluidray::detail::checked_distribution(raw_value(distribution), "distribution");
    });
}

FLUIDRAY_API fluidray_status fluidray_wait(fluidray_context ctx) {
    return guarded(
        "fluidray_wait", ctx, [&](fluidray_context_impl& c) { c.backend->wait(); },
        Track::FrameCall);
}

FLUIDRAY_API fluidray_status fluidray_next_command_sized(fluidray_context ctx,
                                                         fluidray_command* command,
                                                         uint32_t struct_size) {
    return guarded("fluidray_next_command", ctx, [&](fluidray_context_impl& c) {
        if (command == nullptr) invalid("command is NULL");
        // Checked before the command is taken off the queue, so a bad call loses none.
        fluidray::detail::check_struct_size(struct_size, fluidray::detail::command_size_v1,
                                            "struct_size", "fluidray_next_command");
        fluidray::detail::write_struct(command, struct_size, c.backend->next_command(),
                                       fluidray::detail::command_size_v1, "struct_size",
                                       "fluidray_next_command");
    });
}

FLUIDRAY_API fluidray_status fluidray_declare_parameter(fluidray_context ctx, const char* name,
                                                        double min, double max, double value,
                                                        const char* description) {
    return guarded("fluidray_declare_parameter", ctx, [&](fluidray_context_impl& c) {
        check_parameter(name, min, max, value, description);
        c.backend->declare_parameter(name, min, max, value,
                                     description != nullptr ? description : "");
    });
}

FLUIDRAY_API fluidray_status fluidray_ghost_width_needed(fluidray_context ctx, double h_max,
                                                         double* width) {
    return guarded("fluidray_ghost_width_needed", ctx, [&](fluidray_context_impl&) {
        if (width == nullptr) invalid("width is NULL");
        *width = 0.0;
        if (!(h_max >= fluidray::kMinSmoothingLength && h_max <= fluidray::kMaxSmoothingLength))
            invalid("h_max is " + fluidray::detail::num_text(h_max) +
                    ", outside 1e-12..1e12 length units (the smoothing lengths a frame may hold)");
        // The halo fluidray's own distribution builds covers every stage's neighbours.
        *width = fluidray::kHaloWidth * h_max;
    });
}

FLUIDRAY_API fluidray_status fluidray_get_server_endpoint(fluidray_context ctx,
                                                          const char** endpoint) {
    return guarded("fluidray_get_server_endpoint", ctx, [&](fluidray_context_impl& c) {
        if (endpoint == nullptr) invalid("endpoint is NULL");
        *endpoint = c.backend->server_endpoint().c_str();
    });
}

} // extern "C"
