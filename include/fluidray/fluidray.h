/* fluidray.h — the C99 ABI of fluidray: an MPI solver hands its particle arrays to the
 * in-situ renderer every N steps. Stable: only additions (see docs/ABI.md, "Changes"); the
 * structs grow at their end, behind their struct_size. */
#ifndef FLUIDRAY_H
#define FLUIDRAY_H

#include <stddef.h>
#include <stdint.h>

#include "fluidray/fluidray_version.h"

#if defined(_WIN32) && defined(FLUIDRAY_BUILDING)
#define FLUIDRAY_API __declspec(dllexport)
#elif defined(_WIN32)
#define FLUIDRAY_API __declspec(dllimport)
#elif defined(__GNUC__)
#define FLUIDRAY_API __attribute__((visibility("default")))
#else
#define FLUIDRAY_API
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* Opaque handle of one fluidray instance; every call on it is collective over its communicator. */
typedef struct fluidray_context_impl* fluidray_context;

/* Communicator value meaning "no MPI": one process, MPI is never called (like MPI_COMM_SELF). */
#define FLUIDRAY_COMM_NONE (-1)

/* Result of every call; explicit values, never renumbered. */
typedef enum fluidray_status {
    FLUIDRAY_SUCCESS = 0,                 /* the call did what it says */
    FLUIDRAY_ERROR_INVALID_ARGUMENT = 1,  /* a null, out-of-range or inconsistent argument */
    FLUIDRAY_ERROR_INVALID_OPERATION = 2, /* not possible now (render_again before any frame) */
    FLUIDRAY_ERROR_OUT_OF_MEMORY = 3,     /* an allocation failed */
    FLUIDRAY_ERROR_PREPROCESS = 4,        /* building the surface model failed */
    FLUIDRAY_ERROR_RENDER = 5,            /* ray tracing failed */
    FLUIDRAY_ERROR_IO = 6,                /* writing an image or the stats failed */
    FLUIDRAY_ERROR_MPI = 7,               /* an MPI call failed or MPI is not initialised */
    FLUIDRAY_ERROR_UNSUPPORTED = 8,       /* not available in this backend (e.g. the stub) */
    FLUIDRAY_ERROR_UNKNOWN = 9            /* anything else; the message says what */
} fluidray_status;

/* Element type of a strided array; values match fluidray::ScalarType. */
typedef enum fluidray_type {
    FLUIDRAY_TYPE_FLOAT32 = 0, /* float */
    FLUIDRAY_TYPE_FLOAT64 = 1, /* double */
    FLUIDRAY_TYPE_INT32 = 2,   /* int32_t */
    FLUIDRAY_TYPE_INT64 = 3    /* int64_t */
} fluidray_type;

/* Particle kind codes (the paper's four classes), as stored in the kind array. */
typedef enum fluidray_kind {
    FLUIDRAY_KIND_INNER = 0,       /* fluid interior */
    FLUIDRAY_KIND_ISOLATED = 1,    /* splash / few neighbours */
    FLUIDRAY_KIND_WALL = 2,        /* next to a wall */
    FLUIDRAY_KIND_FREE_SURFACE = 3 /* at the free surface */
} fluidray_kind;

/* Render mode; values match fluidray::RenderMode. */
typedef enum fluidray_mode {
    FLUIDRAY_MODE_OPAQUE = 0,     /* first hit, headlight shading */
    FLUIDRAY_MODE_SHADOWS = 1,    /* opaque + hard shadows */
    FLUIDRAY_MODE_AO = 2,         /* opaque + hard shadows + ambient occlusion */
    FLUIDRAY_MODE_TRANSPARENT = 3 /* see-through with absorption and reflection */
} fluidray_mode;

/* Transfer function for colour mapping; values match fluidray::Colormap. */
typedef enum fluidray_colormap {
    FLUIDRAY_COLORMAP_VIRIDIS = 0,  /* perceptually uniform, dark blue to yellow */
    FLUIDRAY_COLORMAP_COOLWARM = 1, /* diverging blue to red */
    FLUIDRAY_COLORMAP_GREYSCALE = 2 /* black to white */
} fluidray_colormap;

/* A strided view of solver memory, not copied unless a stage needs it; data NULL = absent. */
typedef struct fluidray_array {
    const void* data;   /* first element; owned by the caller, read during the call only */
    int32_t type;       /* a fluidray_type value */
    int32_t components; /* scalars per element (3 vectors, 1 scalars); 0 = the slot's default */
    int64_t stride;     /* bytes from one element to the next; 0 = packed */
} fluidray_array;

/* A named per-particle attribute for colour mapping (vectors are mapped by magnitude). */
typedef struct fluidray_attribute {
    const char* name;     /* NUL-terminated; matched case-insensitively against color_by */
    fluidray_array array; /* 1 to 4 components, owned + ghost elements */
} fluidray_attribute;

/* How several ranks build the surface model; values match fluidray::Distribution. */
typedef enum fluidray_distribution {
    FLUIDRAY_DISTRIBUTION_AUTO = 0,  /* halo with several ranks, the solver's memory with one */
    FLUIDRAY_DISTRIBUTION_HALO = 1,  /* per-rank preprocessing with halos, model all-gathered */
    FLUIDRAY_DISTRIBUTION_GATHER = 2 /* every rank gathers all particles and preprocesses them */
} fluidray_distribution;

/* Extensible structs (fluidray_config, fluidray_frame, fluidray_info) begin with struct_size,
 * which the init functions below set to the caller's sizeof. The library reads only the bytes
 * that size covers and defaults the rest, so a program built against an older header keeps
 * working; fields are only ever appended, and every appended field means "default" when 0. */
#define FLUIDRAY_STRUCT_SIZE_MAX 1024 /* larger struct_size values are rejected as garbage */

/* Creation settings; fill with fluidray_config_init, then change fields. Strings are copied. */
typedef struct fluidray_config {
    uint32_t struct_size; /* sizeof(fluidray_config) as the caller knows it; set by init */
    int32_t comm;         /* MPI_Comm_c2f(communicator); default FLUIDRAY_COMM_NONE (no MPI) */
    int32_t width;        /* image width in pixels, 1..16384; default 1920 */
    int32_t height;       /* image height in pixels, 1..16384; default 1080 */
    int32_t mode;         /* a fluidray_mode value; default FLUIDRAY_MODE_OPAQUE */
    int32_t threads;      /* OpenMP threads per rank, >= 0; default 0 = cores / ranks per node */
    int32_t every;        /* work only on steps with step % every == 0, >= 1; default 1 */
    int32_t write_images; /* 1: rank 0 writes <out_dir>/frame_%06d.png (step); default 1 */
    int32_t write_stats;  /* 1: rank 0 appends a JSON line to <out_dir>/stats.jsonl; default 1 */
    int32_t keep_image;   /* 1: render for fluidray_get_image even with no output; default 0 */
    int32_t colormap;     /* a fluidray_colormap value; default FLUIDRAY_COLORMAP_VIRIDIS */
    int32_t distribution; /* a fluidray_distribution value; default FLUIDRAY_DISTRIBUTION_AUTO */
    const char* out_dir;  /* output folder (created if missing); default NULL = write nothing */
    const char* color_by; /* attribute name to colour map; default NULL = uniform surface colour */
    double range_min;     /* lower end of the colour range, attribute units, finite; default 0 */
    double range_max;     /* upper end, > range_min when auto_range is 0; default 1 */
    int32_t auto_range;   /* 1: colour range from the attribute's min/max per frame; default 1 */
    int32_t camera_auto;  /* 1: frame the fluid's bounds with fov_deg; 0: eye/target/up/fov */
    double eye[3];        /* camera position, world units, finite; default (0, 0, 5) */
    double target[3];     /* point looked at, world units, not eye; default (0, 0, 0) */
    double up[3];         /* up direction, not along the view; default (0, 1, 0) */
    double fov_deg;       /* vertical field of view in degrees, (0, 180); default 45 */
    /* Since API 0.3: the live service (docs/PROTOCOL.md) and asynchronous execution. */
    const char* serve_endpoint; /* rank 0 runs a frame server bound here: "tcp://127.0.0.1:PORT"
                                   (PORT "*" = any free one, see fluidray_get_server_endpoint) or
                                   "ipc://PATH"; default NULL = no server */
    int32_t serve_allow_remote; /* 1: serve_endpoint may name a non-loopback address; default 0 */
    int32_t serve_max_clients;  /* clients served at once, 1..1024; default 0 = 64 */
    const char* serve_secret_key_file; /* CURVE: the server's secret key (Z85, docs/PROTOCOL.md);
                                          with serve_allow_list_file; default NULL = no CURVE */
    const char* serve_allow_list_file; /* CURVE: lines "<client public key> watch|steer" */
    double serve_heartbeat_s;   /* clients ping at least this often, (0, 60]; default 0 = 1 s */
    double serve_timeout_s;     /* a silent client is dropped after it, > heartbeat; 0 = 5 s */
    int32_t async;              /* 1: fluidray_execute copies what it needs and returns; the frame
                                   is built in the background (docs/ABI.md); default 0 */
    int32_t reduced_scale;      /* server re-renders after a view change: first a frame with each
                                   side divided by this, 1..8 (1 = none); default 0 = 2 */
    /* Since API 0.5: the error-bounded mode. */
    double tolerance; /* > 0: bound on the depth error against the reference mode (its 99th
                         percentile, units of h_avg); the renderer picks the cheapest settings
                         that meet it (docs/RENDER.md) and stats.jsonl's "intersection" says
                         which; finite, >= 0; default 0 = the default settings */
} fluidray_config;

/* One timestep of particles as the solver holds them: owned particles first, then ghosts. */
typedef struct fluidray_frame {
    uint32_t struct_size;            /* sizeof(fluidray_frame) as the caller knows it */
    uint32_t reserved;               /* 0 */
    int64_t step;                    /* solver step number; names frame_%06d.png */
    double time;                     /* simulation time, solver units, finite */
    double solver_step_s;            /* solver wall-clock seconds per step, finite; < 0 unknown */
    int64_t owned_count;             /* particles owned by this rank, >= 0 (0: an empty rank) */
    int64_t ghost_count;             /* ghost copies stored after the owned ones, >= 0 */
    double constant_h;               /* h of all particles if smoothing_length is absent, 1e-12..1e12 */
    fluidray_array position;         /* 3 x float32/float64, finite; required if any particles */
    fluidray_array velocity;         /* 3 x float32/float64, finite, optional */
    fluidray_array smoothing_length; /* 1 x float32/float64, 1e-12..1e12, optional if constant_h */
    fluidray_array kind;             /* 1 x int32/int64 fluidray_kind codes 0..3, optional */
    const fluidray_attribute* attributes; /* attribute_count named attributes, optional */
    int64_t attribute_count;              /* entries in attributes, 0..1024; names non-empty */
    fluidray_array neighbour_offsets; /* CSR offsets, owned_count + 1 int32/int64, with indices */
    fluidray_array neighbour_indices; /* CSR column indices into owned + ghosts, with offsets */
    /* Since API 0.4: the solver's ghosts and how its lists were built (docs/ABI.md, "Ghosts
     * and neighbour lists"). Ghost arrays have ghost_count elements, the first ghost first. */
    fluidray_array ghost_owner;       /* 1 x int32: the rank owning each ghost's particle */
    fluidray_array ghost_owner_index; /* 1 x int32/int64: its index among the owner's owned */
    fluidray_array ghost_periodic;    /* 1 x int32, optional: 1 = a periodic image */
    double ghost_width;      /* every particle within this distance of an owned one is a ghost
                                (length units, >= 0); 0 = unknown */
    double neighbour_radius; /* rows hold every particle within this many h_i, >= 0; 0 = unknown */
    int32_t neighbour_half;  /* 1: each pair is listed in one of its two rows only */
    int32_t neighbour_self;  /* 1: every row lists its own particle too */
    /* Since API 0.6: ghosts by global id, for solvers that know each ghost's id (a tag) but not
     * its index on the owner's rank (docs/ABI.md, "Ghosts by global id"). */
    fluidray_array particle_id; /* 1 x int64, owned + ghost elements: a global id per particle,
                                   distinct over all ranks' owned particles; a ghost carries its
                                   particle's id. Instead of ghost_owner/_index, optional */
} fluidray_frame;

/* What a context has done so far; for tests, the stub backend and the solver's own logs. */
typedef struct fluidray_info {
    uint32_t struct_size;     /* sizeof(fluidray_info) as the caller knows it; set by get_info */
    int32_t last_status;      /* fluidray_status of the last execute, render_again or wait */
    int64_t execute_calls;    /* successful fluidray_execute calls, skipped steps included */
    int64_t frames_processed; /* frames that were not skipped by `every` */
    int64_t frames_rendered;  /* frames (and render_again calls) that produced an image */
    int64_t frames_failed;    /* execute, render_again and wait calls that returned an error */
    int64_t last_step;        /* step of the last successful execute; -1 before any */
    double last_time;         /* time of the last successful execute */
    int64_t last_owned;       /* owned particles of this rank in the last successful frame */
    int64_t last_ghosts;      /* ghosts of this rank in the last successful frame */
    int64_t last_particles;   /* particles of the last successful frame over all ranks */
    int64_t thick_particles;  /* thick-boundary particles of the last model */
    double preprocess_s;      /* seconds of the last preprocessing */
    double render_s;          /* seconds of the last render */
    double gather_s;          /* seconds of the last MPI gathers */
    int32_t rank;             /* this process's rank in the context's communicator */
    int32_t size;             /* ranks in the communicator */
    int32_t is_stub;          /* 1 in libfluidray_stub (validates and records only) */
    int32_t reserved;         /* 0 */
    /* Since API 0.3 */
    double blocked_s;          /* wall seconds the solver spent in the last fluidray_execute */
    int64_t frames_skipped;    /* async: frames not started because the last one still ran */
    int64_t frames_published;  /* rank 0: frames handed to the frame server (re-renders too) */
    int32_t server_clients;    /* rank 0: clients connected now; 0 without a server */
    int32_t async;             /* 1 when the context runs frames in the background */
    /* Since API 0.4: the last failure of a frame call (the last_* fields above stay those of
     * the last successful frame). */
    int64_t last_failed_step;  /* step of the frame the last failed call was about; -1 none */
    int32_t last_failed_rank;  /* the rank that failed first in it; -1 none */
    int32_t reserved2;         /* 0 */
} fluidray_info;

/* What fluidray_next_command hands the solver: a command a steering client queued. */
typedef enum fluidray_command_kind {
    FLUIDRAY_COMMAND_NONE = 0,   /* nothing queued */
    FLUIDRAY_COMMAND_PAUSE = 1,  /* hold the simulation (keep calling fluidray_next_command) */
    FLUIDRAY_COMMAND_RESUME = 2, /* go on after a pause */
    FLUIDRAY_COMMAND_STOP = 3,   /* end the run cleanly */
    FLUIDRAY_COMMAND_SET = 4     /* set the parameter `name` (declared with
                                    fluidray_declare_parameter, value within its range) */
} fluidray_command_kind;

/* One solver command; extensible like the structs above (struct_size first, fields appended). */
typedef struct fluidray_command {
    uint32_t struct_size; /* sizeof(fluidray_command) as the caller knows it; set by the call */
    int32_t kind;         /* a fluidray_command_kind value */
    int64_t seq;          /* the server's order of solver commands, from 1; 0 with NONE */
    double value;         /* SET: the new value */
    char name[64];        /* SET: the parameter, NUL-terminated; "" otherwise */
} fluidray_command;

/* Called on every error with the user pointer, status and message (valid during the call). */
typedef void (*fluidray_error_function)(void* user_ptr, fluidray_status status,
                                        const char* message);

/* Library version "major.minor.patch" (with " (stub)" in the stub backend). */
FLUIDRAY_API const char* fluidray_version_string(void);
/* API version numbers of the library at run time; any pointer may be NULL. */
FLUIDRAY_API void fluidray_api_version(int32_t* major, int32_t* minor, int32_t* patch);
/* ABI version of the library at run time (its SONAME number); compare FLUIDRAY_ABI_VERSION. */
FLUIDRAY_API int32_t fluidray_abi_version(void);
/* Name of a status value ("FLUIDRAY_ERROR_INVALID_ARGUMENT"); never NULL. */
FLUIDRAY_API const char* fluidray_status_string(fluidray_status status);

/* Fills the struct_size bytes at config with the defaults documented on fluidray_config. */
FLUIDRAY_API fluidray_status fluidray_config_init_sized(fluidray_config* config,
                                                        uint32_t struct_size);
/* Fills the struct_size bytes at frame with zeros, absent arrays and solver_step_s = -1. */
FLUIDRAY_API fluidray_status fluidray_frame_init_sized(fluidray_frame* frame, uint32_t struct_size);
/* Fills *config with the defaults (the caller's sizeof, so a newer library never overruns). */
static inline fluidray_status fluidray_config_init(fluidray_config* config) {
    return fluidray_config_init_sized(config, (uint32_t)sizeof(fluidray_config));
}
/* Fills *frame with zeros, absent arrays, packed strides and solver_step_s = -1. */
static inline fluidray_status fluidray_frame_init(fluidray_frame* frame) {
    return fluidray_frame_init_sized(frame, (uint32_t)sizeof(fluidray_frame));
}

/* Creates a context from *config, collective over config->comm; *out is NULL on failure. */
FLUIDRAY_API fluidray_status fluidray_context_create(const fluidray_config* config,
                                                     fluidray_context* out);
/* Destroys a context and all it holds (collective); the handle is invalid afterwards. */
FLUIDRAY_API fluidray_status fluidray_context_destroy(fluidray_context ctx);

/* Last error of ctx (ctx NULL: of this thread's context-less calls); "" if none; read clears. */
FLUIDRAY_API const char* fluidray_get_last_error(fluidray_context ctx);
/* Sets the function called with user_ptr on each error of ctx (fn NULL removes it). */
FLUIDRAY_API fluidray_status fluidray_set_error_callback(fluidray_context ctx,
                                                         fluidray_error_function fn,
                                                         void* user_ptr);

/* Hands one timestep over: validate, preprocess, render, write (collective). */
FLUIDRAY_API fluidray_status fluidray_execute(fluidray_context ctx, const fluidray_frame* frame);
/* Renders the last model again with the current camera, mode and colours (collective). */
FLUIDRAY_API fluidray_status fluidray_render_again(fluidray_context ctx);
/* Last image on rank 0: RGBA8, row 0 at the top, valid until the next frame; NULL elsewhere. */
FLUIDRAY_API fluidray_status fluidray_get_image(fluidray_context ctx, const uint8_t** rgba,
                                                int32_t* width, int32_t* height);
/* Writes the last image to path on rank 0 (PNG, or any format its extension names). */
FLUIDRAY_API fluidray_status fluidray_write_image(fluidray_context ctx, const char* path);
/* Copies the context's counters and last timings into the struct_size bytes at info. */
FLUIDRAY_API fluidray_status fluidray_get_info_sized(fluidray_context ctx, fluidray_info* info,
                                                     uint32_t struct_size);
/* Copies the context's counters and last timings into *info. */
static inline fluidray_status fluidray_get_info(fluidray_context ctx, fluidray_info* info) {
    return fluidray_get_info_sized(ctx, info, (uint32_t)sizeof(fluidray_info));
}

/* Sets an explicit pinhole camera: world units, vertical field of view in degrees. */
FLUIDRAY_API fluidray_status fluidray_set_camera(fluidray_context ctx, const double eye[3],
                                                 const double target[3], const double up[3],
                                                 double fov_deg);
/* Goes back to the automatic camera: the fluid's bounds framed with the configured fov_deg. */
FLUIDRAY_API fluidray_status fluidray_set_camera_auto(fluidray_context ctx);
/* Sets the render mode. */
FLUIDRAY_API fluidray_status fluidray_set_mode(fluidray_context ctx, fluidray_mode mode);
/* Sets the image size in pixels, each side 1..16384. */
FLUIDRAY_API fluidray_status fluidray_set_image_size(fluidray_context ctx, int32_t width,
                                                     int32_t height);
/* Colour maps attribute name (NULL or "" = off) over [min, max], or the data range if auto. */
FLUIDRAY_API fluidray_status fluidray_set_color_map(fluidray_context ctx, const char* name,
                                                    fluidray_colormap colormap, double range_min,
                                                    double range_max, int32_t auto_range);
/* 1: render and keep the image for fluidray_get_image even when nothing is written. */
FLUIDRAY_API fluidray_status fluidray_set_keep_image(fluidray_context ctx, int32_t keep);
/* Sets the output folder (NULL or "" = none) and what rank 0 writes there. */
FLUIDRAY_API fluidray_status fluidray_set_output(fluidray_context ctx, const char* out_dir,
                                                 int32_t write_images, int32_t write_stats);
/* Adds static triangles (world units; vertices 3 x float, indices 3 x int per triangle); copied. */
FLUIDRAY_API fluidray_status fluidray_add_triangles(fluidray_context ctx,
                                                    const fluidray_array* vertices,
                                                    int64_t vertex_count,
                                                    const fluidray_array* indices,
                                                    int64_t triangle_count, const float rgb[3]);
/* Removes all static triangles. */
FLUIDRAY_API fluidray_status fluidray_clear_triangles(fluidray_context ctx);
/* Sets how several ranks build the model from the next frame on (a fluidray_distribution). */
FLUIDRAY_API fluidray_status fluidray_set_distribution(fluidray_context ctx,
                                                       fluidray_distribution distribution);

/* Since API 0.3: the live service and asynchronous execution. */
/* Waits for the frame running in the background (async) and returns its status (collective);
 * SUCCESS at once without one. fluidray_context_destroy waits too. */
FLUIDRAY_API fluidray_status fluidray_wait(fluidray_context ctx);
/* The next command a steering client queued for the solver, or kind NONE (collective: rank 0's
 * queue, the same command on every rank). Call it at the solver's own pace, e.g. every step. */
FLUIDRAY_API fluidray_status fluidray_next_command_sized(fluidray_context ctx,
                                                         fluidray_command* command,
                                                         uint32_t struct_size);
static inline fluidray_status fluidray_next_command(fluidray_context ctx,
                                                    fluidray_command* command) {
    return fluidray_next_command_sized(ctx, command, (uint32_t)sizeof(fluidray_command));
}
/* Declares (or updates the value of) a numeric solver parameter that steering clients may set
 * within [min, max]; name 1..63 characters of [A-Za-z0-9_.-]. A no-op without a server. */
FLUIDRAY_API fluidray_status fluidray_declare_parameter(fluidray_context ctx, const char* name,
                                                        double min, double max, double value,
                                                        const char* description);
/* Since API 0.4: how wide a ghost layer fluidray needs (length units) when the largest h of
 * the frame is h_max, so that a solver that can widen its halo does so once before its first
 * frame. Not collective. */
FLUIDRAY_API fluidray_status fluidray_ghost_width_needed(fluidray_context ctx, double h_max,
                                                         double* width);
/* The frame server's bound endpoint on rank 0 ("tcp://127.0.0.1:41234"); "" on other ranks and
 * without a server. Valid while ctx lives. */
FLUIDRAY_API fluidray_status fluidray_get_server_endpoint(fluidray_context ctx,
                                                          const char** endpoint);

#ifdef __cplusplus
} /* extern "C" */
#endif

#endif /* FLUIDRAY_H */
