/* A solver's view of the C ABI in plain C99 (-std=c99 -pedantic -Werror): MPI_Init, a context on
 * MPI_COMM_WORLD, one full frame from strided arrays written to disk, the steering calls, a
 * re-render with another camera and mode, the image fetched; run against libfluidray or
 * libfluidray_stub. */
#include "fluidray/fluidray.h"
#include "particles.h"
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int failures = 0;
#define CHECK(cond)                                                                                \
    do {                                                                                           \
        if (!(cond)) {                                                                             \
            printf("%s:%d: CHECK(%s) failed\n", __FILE__, __LINE__, #cond);                        \
            ++failures;                                                                            \
        }                                                                                          \
    } while (0)
#define CALL(expr)                                                                                 \
    do {                                                                                           \
        fluidray_status st_ = (expr);                                                              \
        if (st_ != FLUIDRAY_SUCCESS) {                                                             \
            printf("%s:%d: %s returned %s: %s\n", __FILE__, __LINE__, #expr,                       \
                   fluidray_status_string(st_), fluidray_get_last_error(ctx));                     \
            ++failures;                                                                            \
        }                                                                                          \
    } while (0)

/* Counts errors reported through the callback. */
static void on_error(void* user, fluidray_status status, const char* message) {
    int* count = (int*)user;
    ++*count;
    printf("callback: %s: %s\n", fluidray_status_string(status), message);
}

static int file_exists(const char* path) {
    FILE* f = fopen(path, "rb");
    if (f == NULL) return 0;
    fclose(f);
    return 1;
}

/* Whether the stats file has a line for step 42 with the fields the spec asks for. */
static int stats_has_step(const char* path) {
    char line[8192];
    int found = 0;
    FILE* f = fopen(path, "r");
    if (f == NULL) return 0;
    while (fgets(line, sizeof line, f) != NULL)
        if (strstr(line, "\"step\":42") && strstr(line, "\"preprocess_s\"") &&
            strstr(line, "\"render_s\"") && strstr(line, "\"gather_s\"") &&
            strstr(line, "\"solver_step_s\":0.25") && strstr(line, "\"kernels_per_ray_mean\""))
            found = 1;
    fclose(f);
    return found;
}

int main(int argc, char** argv) {
    const char* out_dir = argc > 1 ? argv[1] : "c99_out";
    char png[1024], stats[1024];
    fluidray_context ctx = NULL;
    fluidray_config config;
    fluidray_frame frame;
    fluidray_attribute pressure;
    fluidray_info info;
    fluidray_command command;
    const char* endpoint = NULL;
    test_particle* particles;
    int64_t n;
    int errors = 0, rank = 0, stub;
    const uint8_t* rgba = NULL;
    int32_t w = 0, h = 0;
    unsigned long sum1 = 0, sum2 = 0;
    long i;

    MPI_Init(&argc, &argv);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    CHECK(fluidray_abi_version() == FLUIDRAY_ABI_VERSION);
    printf("fluidray %s\n", fluidray_version_string());

    sprintf(png, "%s/frame_000042.png", out_dir);
    sprintf(stats, "%s/stats.jsonl", out_dir);
    remove(png);
    remove(stats);

    CALL(fluidray_config_init(&config));
    config.comm = (int32_t)MPI_Comm_c2f(MPI_COMM_WORLD);
    config.width = 64;
    config.height = 48;
    config.out_dir = out_dir;
    config.color_by = "pressure";
    config.colormap = FLUIDRAY_COLORMAP_COOLWARM;
    config.keep_image = 1;
    CALL(fluidray_context_create(&config, &ctx));
    if (ctx == NULL) {
        printf("no context: %s\n", fluidray_get_last_error(NULL));
        MPI_Finalize();
        return 1;
    }
    CALL(fluidray_set_error_callback(ctx, on_error, &errors));
    /* A floor under the fluid, copied by the library. */
    {
        const double floor_xyz[12] = {-2, -0.3, -2, 9, -0.3, -2, 9, -0.3, 6, -2, -0.3, 6};
        const int64_t floor_tri[6] = {0, 1, 2, 0, 2, 3};
        const float grey[3] = {0.6f, 0.6f, 0.6f};
        fluidray_array v, t;
        v.data = floor_xyz;
        v.type = FLUIDRAY_TYPE_FLOAT64;
        v.components = 3;
        v.stride = 0;
        t.data = floor_tri;
        t.type = FLUIDRAY_TYPE_INT64;
        t.components = 3;
        t.stride = 0;
        CALL(fluidray_add_triangles(ctx, &v, 4, &t, 2, grey));
    }
    CALL(fluidray_get_info(ctx, &info));
    stub = info.is_stub;

    particles = (test_particle*)malloc(sizeof(test_particle) * 16 * 10 * 8);
    n = test_block(particles, 16, 10, 8, 1.0);
    test_frame(&frame, particles, n, &pressure, 1);
    frame.step = 42;
    frame.time = 4.2;
    frame.solver_step_s = 0.25;
    CALL(fluidray_execute(ctx, &frame));

    CALL(fluidray_get_info(ctx, &info));
    CHECK(info.execute_calls == 1);
    CHECK(info.last_step == 42);
    CHECK(info.last_owned == n);
    CHECK(info.async == 0 && info.frames_skipped == 0 && info.server_clients == 0);
    CHECK(info.blocked_s > 0.0);
    CHECK(info.last_failed_step == -1 && info.last_failed_rank == -1);
    /* The ghost layer a solver would widen its halo to before its first frame (h_max = 1). */
    {
        double width = 0.0;
        CALL(fluidray_ghost_width_needed(ctx, 1.0, &width));
        CHECK(width == 3.0);
    }

    /* The steering calls without a server: a parameter declared, no command, no endpoint; a
     * synchronous context has no frame in the background. */
    CALL(fluidray_declare_parameter(ctx, "inflow.speed", 0.0, 2.0, 1.0, "inflow speed, m/s"));
    memset(&command, 0x5a, sizeof command);
    CALL(fluidray_next_command(ctx, &command));
    CHECK(command.struct_size == sizeof command && command.kind == FLUIDRAY_COMMAND_NONE);
    CALL(fluidray_get_server_endpoint(ctx, &endpoint));
    CHECK(endpoint != NULL && endpoint[0] == '\0');
    CALL(fluidray_wait(ctx));
    if (stub) {
        CHECK(fluidray_get_image(ctx, &rgba, &w, &h) == FLUIDRAY_ERROR_UNSUPPORTED);
        CHECK(strstr(fluidray_get_last_error(ctx), "stub") != NULL);
        CHECK(errors == 1);
    } else {
        CHECK(info.frames_rendered == 1);
        CHECK(info.thick_particles > 0);
        if (rank == 0) {
            CHECK(file_exists(png));
            CHECK(stats_has_step(stats));
            CALL(fluidray_get_image(ctx, &rgba, &w, &h));
            CHECK(rgba != NULL && w == 64 && h == 48);
            if (rgba != NULL)
                for (i = 0; i < 4L * w * h; ++i)
                    sum1 += rgba[i] * (unsigned long)(i % 251 + 1);
        }
        /* Only the camera and the mode change: no preprocessing, the last model again. */
        {
            const double eye[3] = {3.0, 8.0, 14.0}, target[3] = {3.0, 1.0, 1.5}, up[3] = {0, 1, 0};
            CALL(fluidray_set_camera(ctx, eye, target, up, 40.0));
        }
        CALL(fluidray_set_mode(ctx, FLUIDRAY_MODE_SHADOWS));
        CALL(fluidray_render_again(ctx));
        CALL(fluidray_get_info(ctx, &info));
        CHECK(info.frames_rendered == 2);
        CHECK(info.frames_processed == 1);
        if (rank == 0) {
            CALL(fluidray_get_image(ctx, &rgba, &w, &h));
            if (rgba != NULL)
                for (i = 0; i < 4L * w * h; ++i)
                    sum2 += rgba[i] * (unsigned long)(i % 251 + 1);
            CHECK(sum1 != sum2);
        }
        CHECK(errors == 0);
    }
    /* A bad call reports through status, message and callback; the next call works again. */
    {
        int before = errors;
        CHECK(fluidray_execute(ctx, NULL) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
        CHECK(errors == before + 1);
        CHECK(strstr(fluidray_get_last_error(ctx), "frame is NULL") != NULL);
        CHECK(strcmp(fluidray_get_last_error(ctx), "") == 0);
        CALL(fluidray_get_info(ctx, &info));
        CHECK(info.last_failed_step == -1 && info.last_failed_rank == 0); /* no frame, no step */
        frame.step = 43;
        CALL(fluidray_execute(ctx, &frame));
    }
    CALL(fluidray_context_destroy(ctx));
    free(particles);
    MPI_Finalize();
    printf("%s\n", failures == 0 ? "c99 frame: OK" : "c99 frame: FAILED");
    return failures == 0 ? 0 : 1;
}
