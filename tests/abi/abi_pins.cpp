// ABI pins of fluidray.h: enum values, function signatures and struct layouts (x86-64 / LP64).
// Only add assertions: changing or removing one means the ABI changed (bump FLUIDRAY_ABI_VERSION).
#include "fluidray/fluidray.h"
#include "fluidray/frame.hpp"
#include "fluidray/insitu.hpp"
#include "fluidray/render.hpp"
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <type_traits>

// --- enum values ---
static_assert(FLUIDRAY_COMM_NONE == -1, "");
static_assert(FLUIDRAY_SUCCESS == 0, "");
static_assert(FLUIDRAY_ERROR_INVALID_ARGUMENT == 1, "");
static_assert(FLUIDRAY_ERROR_INVALID_OPERATION == 2, "");
static_assert(FLUIDRAY_ERROR_OUT_OF_MEMORY == 3, "");
static_assert(FLUIDRAY_ERROR_PREPROCESS == 4, "");
static_assert(FLUIDRAY_ERROR_RENDER == 5, "");
static_assert(FLUIDRAY_ERROR_IO == 6, "");
static_assert(FLUIDRAY_ERROR_MPI == 7, "");
static_assert(FLUIDRAY_ERROR_UNSUPPORTED == 8, "");
static_assert(FLUIDRAY_ERROR_UNKNOWN == 9, "");
static_assert(FLUIDRAY_TYPE_FLOAT32 == 0 && FLUIDRAY_TYPE_FLOAT64 == 1, "");
static_assert(FLUIDRAY_TYPE_INT32 == 2 && FLUIDRAY_TYPE_INT64 == 3, "");
static_assert(FLUIDRAY_KIND_INNER == 0 && FLUIDRAY_KIND_ISOLATED == 1, "");
static_assert(FLUIDRAY_KIND_WALL == 2 && FLUIDRAY_KIND_FREE_SURFACE == 3, "");
static_assert(FLUIDRAY_MODE_OPAQUE == 0 && FLUIDRAY_MODE_SHADOWS == 1, "");
static_assert(FLUIDRAY_MODE_AO == 2 && FLUIDRAY_MODE_TRANSPARENT == 3, "");
static_assert(FLUIDRAY_COLORMAP_VIRIDIS == 0 && FLUIDRAY_COLORMAP_COOLWARM == 1, "");
static_assert(FLUIDRAY_COLORMAP_GREYSCALE == 2, "");
static_assert(FLUIDRAY_DISTRIBUTION_AUTO == 0 && FLUIDRAY_DISTRIBUTION_HALO == 1, "");
static_assert(FLUIDRAY_DISTRIBUTION_GATHER == 2, "");
static_assert(sizeof(fluidray_distribution) == 4, "");
static_assert(FLUIDRAY_COMMAND_NONE == 0 && FLUIDRAY_COMMAND_PAUSE == 1, "");
static_assert(FLUIDRAY_COMMAND_RESUME == 2 && FLUIDRAY_COMMAND_STOP == 3, "");
static_assert(FLUIDRAY_COMMAND_SET == 4, "");
static_assert(sizeof(fluidray_command_kind) == 4, "");
static_assert(FLUIDRAY_STRUCT_SIZE_MAX == 1024, "");
static_assert(FLUIDRAY_ABI_VERSION == 2, "ABI 2: the structs carry struct_size");
static_assert(sizeof(fluidray_status) == 4 && sizeof(fluidray_mode) == 4, "");
static_assert(sizeof(fluidray_colormap) == 4 && sizeof(fluidray_type) == 4, "");

// The C values match the C++ API's (the adaptor casts between them).
static_assert(static_cast<int>(fluidray::ScalarType::Float32) == FLUIDRAY_TYPE_FLOAT32, "");
static_assert(static_cast<int>(fluidray::ScalarType::Float64) == FLUIDRAY_TYPE_FLOAT64, "");
static_assert(static_cast<int>(fluidray::ScalarType::Int32) == FLUIDRAY_TYPE_INT32, "");
static_assert(static_cast<int>(fluidray::ScalarType::Int64) == FLUIDRAY_TYPE_INT64, "");
static_assert(static_cast<int>(fluidray::Kind::Inner) == FLUIDRAY_KIND_INNER, "");
static_assert(static_cast<int>(fluidray::Kind::Isolated) == FLUIDRAY_KIND_ISOLATED, "");
static_assert(static_cast<int>(fluidray::Kind::Wall) == FLUIDRAY_KIND_WALL, "");
static_assert(static_cast<int>(fluidray::Kind::FreeSurface) == FLUIDRAY_KIND_FREE_SURFACE, "");
static_assert(static_cast<int>(fluidray::RenderMode::Opaque) == FLUIDRAY_MODE_OPAQUE, "");
static_assert(static_cast<int>(fluidray::RenderMode::Shadows) == FLUIDRAY_MODE_SHADOWS, "");
static_assert(static_cast<int>(fluidray::RenderMode::AO) == FLUIDRAY_MODE_AO, "");
static_assert(static_cast<int>(fluidray::RenderMode::Transparent) == FLUIDRAY_MODE_TRANSPARENT, "");
static_assert(static_cast<int>(fluidray::Colormap::Viridis) == FLUIDRAY_COLORMAP_VIRIDIS, "");
static_assert(static_cast<int>(fluidray::Colormap::Coolwarm) == FLUIDRAY_COLORMAP_COOLWARM, "");
static_assert(static_cast<int>(fluidray::Colormap::Greyscale) == FLUIDRAY_COLORMAP_GREYSCALE, "");
static_assert(static_cast<int>(fluidray::Distribution::Auto) == FLUIDRAY_DISTRIBUTION_AUTO, "");
static_assert(static_cast<int>(fluidray::Distribution::Halo) == FLUIDRAY_DISTRIBUTION_HALO, "");
static_assert(static_cast<int>(fluidray::Distribution::Gather) == FLUIDRAY_DISTRIBUTION_GATHER, "");

// --- signatures ---
#define PIN(fn, type) static_assert(std::is_same<decltype(&fn), type>::value, #fn)
using ctx_t = fluidray_context;
using st = fluidray_status;
PIN(fluidray_version_string, const char* (*)(void));
PIN(fluidray_api_version, void (*)(int32_t*, int32_t*, int32_t*));
PIN(fluidray_abi_version, int32_t (*)(void));
PIN(fluidray_status_string, const char* (*)(fluidray_status));
PIN(fluidray_config_init_sized, st (*)(fluidray_config*, uint32_t));
PIN(fluidray_frame_init_sized, st (*)(fluidray_frame*, uint32_t));
PIN(fluidray_config_init, st (*)(fluidray_config*)); // static inline in the header
PIN(fluidray_frame_init, st (*)(fluidray_frame*));   // static inline in the header
PIN(fluidray_context_create, st (*)(const fluidray_config*, ctx_t*));
PIN(fluidray_context_destroy, st (*)(ctx_t));
PIN(fluidray_get_last_error, const char* (*)(ctx_t));
PIN(fluidray_set_error_callback, st (*)(ctx_t, fluidray_error_function, void*));
PIN(fluidray_execute, st (*)(ctx_t, const fluidray_frame*));
PIN(fluidray_render_again, st (*)(ctx_t));
PIN(fluidray_get_image, st (*)(ctx_t, const uint8_t**, int32_t*, int32_t*));
PIN(fluidray_write_image, st (*)(ctx_t, const char*));
PIN(fluidray_get_info_sized, st (*)(ctx_t, fluidray_info*, uint32_t));
PIN(fluidray_get_info, st (*)(ctx_t, fluidray_info*)); // static inline in the header
PIN(fluidray_set_camera, st (*)(ctx_t, const double*, const double*, const double*, double));
PIN(fluidray_set_camera_auto, st (*)(ctx_t));
PIN(fluidray_set_mode, st (*)(ctx_t, fluidray_mode));
PIN(fluidray_set_image_size, st (*)(ctx_t, int32_t, int32_t));
PIN(fluidray_set_color_map, st (*)(ctx_t, const char*, fluidray_colormap, double, double, int32_t));
PIN(fluidray_set_keep_image, st (*)(ctx_t, int32_t));
PIN(fluidray_set_output, st (*)(ctx_t, const char*, int32_t, int32_t));
PIN(fluidray_add_triangles,
    st (*)(ctx_t, const fluidray_array*, int64_t, const fluidray_array*, int64_t, const float*));
PIN(fluidray_clear_triangles, st (*)(ctx_t));
PIN(fluidray_set_distribution, st (*)(ctx_t, fluidray_distribution));
PIN(fluidray_wait, st (*)(ctx_t));
PIN(fluidray_next_command_sized, st (*)(ctx_t, fluidray_command*, uint32_t));
PIN(fluidray_next_command, st (*)(ctx_t, fluidray_command*)); // static inline in the header
PIN(fluidray_declare_parameter, st (*)(ctx_t, const char*, double, double, double, const char*));
PIN(fluidray_get_server_endpoint, st (*)(ctx_t, const char**));
PIN(fluidray_ghost_width_needed, st (*)(ctx_t, double, double*));
static_assert(
    std::is_same<fluidray_error_function, void (*)(void*, fluidray_status, const char*)>::value,
    "");

// --- struct layouts ---
#define AT(type, field, offset) static_assert(offsetof(type, field) == offset, #type "." #field)
static_assert(sizeof(fluidray_array) == 24, "");
AT(fluidray_array, data, 0);
AT(fluidray_array, type, 8);
AT(fluidray_array, components, 12);
AT(fluidray_array, stride, 16);

static_assert(sizeof(fluidray_attribute) == 32, "");
AT(fluidray_attribute, name, 0);
AT(fluidray_attribute, array, 8);

// ABI 2: struct_size first in every struct the library reads or fills; the first sizes with it
// are the minimum struct_size the library accepts (adaptor/structs.hpp): config 168, frame 216,
// info 128 (API 0.2), command 88 (API 0.3). The sizes below are the current header's (API 0.4).
static_assert(sizeof(fluidray_config) == 232, "");
AT(fluidray_config, struct_size, 0);
static_assert(sizeof(fluidray_config::struct_size) == 4, "");
AT(fluidray_config, comm, 4);
AT(fluidray_config, width, 8);
AT(fluidray_config, height, 12);
AT(fluidray_config, mode, 16);
AT(fluidray_config, threads, 20);
AT(fluidray_config, every, 24);
AT(fluidray_config, write_images, 28);
AT(fluidray_config, write_stats, 32);
AT(fluidray_config, keep_image, 36);
AT(fluidray_config, colormap, 40);
AT(fluidray_config, distribution, 44);
AT(fluidray_config, out_dir, 48);
AT(fluidray_config, color_by, 56);
AT(fluidray_config, range_min, 64);
AT(fluidray_config, range_max, 72);
AT(fluidray_config, auto_range, 80);
AT(fluidray_config, camera_auto, 84);
AT(fluidray_config, eye, 88);
AT(fluidray_config, target, 112);
AT(fluidray_config, up, 136);
AT(fluidray_config, fov_deg, 160);
// API 0.3
AT(fluidray_config, serve_endpoint, 168);
AT(fluidray_config, serve_allow_remote, 176);
AT(fluidray_config, serve_max_clients, 180);
AT(fluidray_config, serve_secret_key_file, 184);
AT(fluidray_config, serve_allow_list_file, 192);
AT(fluidray_config, serve_heartbeat_s, 200);
AT(fluidray_config, serve_timeout_s, 208);
AT(fluidray_config, async, 216);
AT(fluidray_config, reduced_scale, 220);
AT(fluidray_config, tolerance, 224);

static_assert(sizeof(fluidray_frame) == 336, ""); // 312 in API 0.4-0.5, 216 in 0.2-0.3
AT(fluidray_frame, struct_size, 0);
static_assert(sizeof(fluidray_frame::struct_size) == 4, "");
AT(fluidray_frame, reserved, 4);
AT(fluidray_frame, step, 8);
AT(fluidray_frame, time, 16);
AT(fluidray_frame, solver_step_s, 24);
AT(fluidray_frame, owned_count, 32);
AT(fluidray_frame, ghost_count, 40);
AT(fluidray_frame, constant_h, 48);
AT(fluidray_frame, position, 56);
AT(fluidray_frame, velocity, 80);
AT(fluidray_frame, smoothing_length, 104);
AT(fluidray_frame, kind, 128);
AT(fluidray_frame, attributes, 152);
AT(fluidray_frame, attribute_count, 160);
AT(fluidray_frame, neighbour_offsets, 168);
AT(fluidray_frame, neighbour_indices, 192);
// API 0.4
AT(fluidray_frame, ghost_owner, 216);
AT(fluidray_frame, ghost_owner_index, 240);
AT(fluidray_frame, ghost_periodic, 264);
AT(fluidray_frame, ghost_width, 288);
AT(fluidray_frame, neighbour_radius, 296);
AT(fluidray_frame, neighbour_half, 304);
AT(fluidray_frame, neighbour_self, 308);
// API 0.6
AT(fluidray_frame, particle_id, 312);

static_assert(sizeof(fluidray_info) == 176, "");
AT(fluidray_info, struct_size, 0);
static_assert(sizeof(fluidray_info::struct_size) == 4, "");
AT(fluidray_info, last_status, 4);
AT(fluidray_info, execute_calls, 8);
AT(fluidray_info, frames_processed, 16);
AT(fluidray_info, frames_rendered, 24);
AT(fluidray_info, frames_failed, 32);
AT(fluidray_info, last_step, 40);
AT(fluidray_info, last_time, 48);
AT(fluidray_info, last_owned, 56);
AT(fluidray_info, last_ghosts, 64);
AT(fluidray_info, last_particles, 72);
AT(fluidray_info, thick_particles, 80);
AT(fluidray_info, preprocess_s, 88);
AT(fluidray_info, render_s, 96);
AT(fluidray_info, gather_s, 104);
AT(fluidray_info, rank, 112);
AT(fluidray_info, size, 116);
AT(fluidray_info, is_stub, 120);
AT(fluidray_info, reserved, 124);
// API 0.3
AT(fluidray_info, blocked_s, 128);
AT(fluidray_info, frames_skipped, 136);
AT(fluidray_info, frames_published, 144);
AT(fluidray_info, server_clients, 152);
AT(fluidray_info, async, 156);
// API 0.4
AT(fluidray_info, last_failed_step, 160);
AT(fluidray_info, last_failed_rank, 168);
AT(fluidray_info, reserved2, 172);

static_assert(sizeof(fluidray_command) == 88, "");
AT(fluidray_command, struct_size, 0);
static_assert(sizeof(fluidray_command::struct_size) == 4, "");
AT(fluidray_command, kind, 4);
AT(fluidray_command, seq, 8);
AT(fluidray_command, value, 16);
AT(fluidray_command, name, 24);
static_assert(sizeof(fluidray_command::name) == 64, "");

static_assert(std::is_standard_layout<fluidray_frame>::value, "");
static_assert(std::is_trivially_copyable<fluidray_config>::value, "");
static_assert(std::is_trivially_copyable<fluidray_command>::value, "");

// Run time: the library linked is the one the header describes.
int main() {
    int failures = 0;
    int32_t major = -1, minor = -1, patch = -1;
    fluidray_api_version(&major, &minor, &patch);
    if (major != FLUIDRAY_API_VERSION_MAJOR || minor != FLUIDRAY_API_VERSION_MINOR ||
        patch != FLUIDRAY_API_VERSION_PATCH) {
        std::printf("API version %d.%d.%d, header says %s\n", major, minor, patch,
                    FLUIDRAY_API_VERSION_STRING);
        ++failures;
    }
    if (fluidray_abi_version() != FLUIDRAY_ABI_VERSION) {
        std::printf("ABI version %d, header says %d\n", fluidray_abi_version(),
                    FLUIDRAY_ABI_VERSION);
        ++failures;
    }
    if (std::strncmp(fluidray_version_string(), FLUIDRAY_API_VERSION_STRING,
                     std::strlen(FLUIDRAY_API_VERSION_STRING)) != 0) {
        std::printf("version string '%s'\n", fluidray_version_string());
        ++failures;
    }
    const int values[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9};
    const char* names[] = {"FLUIDRAY_SUCCESS",
                           "FLUIDRAY_ERROR_INVALID_ARGUMENT",
                           "FLUIDRAY_ERROR_INVALID_OPERATION",
                           "FLUIDRAY_ERROR_OUT_OF_MEMORY",
                           "FLUIDRAY_ERROR_PREPROCESS",
                           "FLUIDRAY_ERROR_RENDER",
                           "FLUIDRAY_ERROR_IO",
                           "FLUIDRAY_ERROR_MPI",
                           "FLUIDRAY_ERROR_UNSUPPORTED",
                           "FLUIDRAY_ERROR_UNKNOWN"};
    for (int i = 0; i < 10; ++i)
        if (std::strcmp(fluidray_status_string(static_cast<fluidray_status>(values[i])),
                        names[i]) != 0) {
            std::printf("status %d is named '%s'\n", values[i],
                        fluidray_status_string(static_cast<fluidray_status>(values[i])));
            ++failures;
        }
    // The init functions set struct_size to the caller's sizeof.
    fluidray_config config;
    fluidray_frame frame;
    std::memset(&config, 0xab, sizeof config);
    std::memset(&frame, 0xab, sizeof frame);
    if (fluidray_config_init(&config) != FLUIDRAY_SUCCESS || config.struct_size != 232 ||
        fluidray_frame_init(&frame) != FLUIDRAY_SUCCESS || frame.struct_size != 336 ||
        frame.reserved != 0) {
        std::printf("init: struct_size %u / %u\n", config.struct_size, frame.struct_size);
        ++failures;
    }
    // Every field appended in API 0.3 defaults to 0 / NULL (what an older header's caller gets).
    if (config.serve_endpoint != nullptr || config.serve_allow_remote != 0 ||
        config.serve_max_clients != 0 || config.serve_secret_key_file != nullptr ||
        config.serve_allow_list_file != nullptr || config.serve_heartbeat_s != 0.0 ||
        config.serve_timeout_s != 0.0 || config.async != 0 || config.reduced_scale != 0) {
        std::printf("init: an API 0.3 field of the config is not 0\n");
        ++failures;
    }
    if (config.tolerance != 0.0) { // API 0.5
        std::printf("init: config.tolerance is not 0\n");
        ++failures;
    }
    // And every field of the frame appended in API 0.4.
    if (frame.ghost_owner.data != nullptr || frame.ghost_owner_index.data != nullptr ||
        frame.ghost_periodic.data != nullptr || frame.ghost_width != 0.0 ||
        frame.neighbour_radius != 0.0 || frame.neighbour_half != 0 || frame.neighbour_self != 0) {
        std::printf("init: an API 0.4 field of the frame is not 0\n");
        ++failures;
    }
    if (frame.particle_id.data != nullptr || frame.particle_id.stride != 0) { // API 0.6
        std::printf("init: frame.particle_id is not absent\n");
        ++failures;
    }
    std::printf("%s: %s\n", fluidray_version_string(), failures == 0 ? "ABI pins hold" : "FAILED");
    return failures == 0 ? 0 : 1;
}
