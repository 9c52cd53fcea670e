/* libfluidray_stub as a solver's integration test uses it: no MPI (FLUIDRAY_COMM_NONE), every
 * call checked like libfluidray and recorded (counts, last step), `every` honoured, no images,
 * no frame server. */
#include "fluidray/fluidray.h"
#include "particles.h"
#include <math.h>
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

int main(void) {
    fluidray_context ctx = NULL;
    fluidray_config config;
    fluidray_frame frame;
    fluidray_attribute pressure;
    fluidray_info info;
    test_particle particles[6 * 6 * 6];
    fluidray_command command;
    const char* endpoint = NULL;
    const uint8_t* rgba = NULL;
    int32_t w = 0, h = 0;
    int64_t n, step;
    float saved;

    CHECK(strstr(fluidray_version_string(), "(stub)") != NULL);
    CHECK(fluidray_config_init(&config) == FLUIDRAY_SUCCESS);
    CHECK(config.comm == FLUIDRAY_COMM_NONE);
    config.every = 10;
    config.out_dir = "never-written";
    CHECK(fluidray_context_create(&config, &ctx) == FLUIDRAY_SUCCESS);

    n = test_block(particles, 6, 6, 6, 0.1);
    test_frame(&frame, particles, n, &pressure, 1);
    for (step = 0; step < 26; ++step) {
        frame.step = step;
        frame.time = 0.01 * (double)step;
        CHECK(fluidray_execute(ctx, &frame) == FLUIDRAY_SUCCESS);
    }
    CHECK(fluidray_get_info(ctx, &info) == FLUIDRAY_SUCCESS);
    CHECK(info.is_stub == 1);
    CHECK(info.execute_calls == 26);
    CHECK(info.frames_processed == 3); /* steps 0, 10, 20 */
    CHECK(info.frames_rendered == 0);
    CHECK(info.last_step == 25);
    CHECK(fabs(info.last_time - 0.25) < 1e-12);
    CHECK(info.last_owned == n);
    CHECK(info.rank == 0 && info.size == 1);

    /* The stub checks data like the real library: a NaN on a processed step is an error. */
    saved = particles[5].x[1];
    particles[5].x[1] = (float)NAN;
    frame.step = 30;
    CHECK(fluidray_execute(ctx, &frame) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(strstr(fluidray_get_last_error(ctx), "frame->position") != NULL);
    particles[5].x[1] = saved;
    CHECK(fluidray_execute(ctx, &frame) == FLUIDRAY_SUCCESS);

    /* C may pass any int for an enum; out-of-range values are rejected by name. */
    CHECK(fluidray_set_mode(ctx, (fluidray_mode)7) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(strstr(fluidray_get_last_error(ctx), "mode is 7") != NULL);
    CHECK(fluidray_set_color_map(ctx, "pressure", (fluidray_colormap)-2, 0, 1, 1) ==
          FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(strstr(fluidray_get_last_error(ctx), "colormap is -2") != NULL);
    CHECK(strcmp(fluidray_status_string((fluidray_status)42), "FLUIDRAY_STATUS_INVALID") == 0);

    CHECK(fluidray_render_again(ctx) == FLUIDRAY_SUCCESS);
    CHECK(fluidray_get_image(ctx, &rgba, &w, &h) == FLUIDRAY_ERROR_UNSUPPORTED);
    CHECK(rgba == NULL && w == 0 && h == 0);
    CHECK(fluidray_write_image(ctx, "x.png") == FLUIDRAY_ERROR_UNSUPPORTED);

    /* The live service's calls work without a server: nothing queued, nothing to wait for. */
    CHECK(fluidray_wait(ctx) == FLUIDRAY_SUCCESS);
    memset(&command, 0x5a, sizeof command);
    CHECK(fluidray_next_command(ctx, &command) == FLUIDRAY_SUCCESS);
    CHECK(command.struct_size == sizeof command && command.kind == FLUIDRAY_COMMAND_NONE);
    CHECK(command.seq == 0 && command.name[0] == '\0');
    CHECK(fluidray_declare_parameter(ctx, "inflow", 0.0, 2.0, 1.0, "m/s") == FLUIDRAY_SUCCESS);
    CHECK(fluidray_get_server_endpoint(ctx, &endpoint) == FLUIDRAY_SUCCESS);
    CHECK(endpoint != NULL && strcmp(endpoint, "") == 0);
    CHECK(fluidray_context_destroy(ctx) == FLUIDRAY_SUCCESS);
    CHECK(fluidray_get_info(ctx, &info) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(strstr(fluidray_get_last_error(NULL), "not a live context") != NULL);

    /* No frame server in the stub (it links no ZeroMQ): a clear refusal, not a silent run. */
    config.serve_endpoint = "tcp://127.0.0.1:*";
    CHECK(fluidray_context_create(&config, &ctx) == FLUIDRAY_ERROR_UNSUPPORTED);
    CHECK(ctx == NULL);
    CHECK(strstr(fluidray_get_last_error(NULL), "no frame server (config->serve_endpoint)") !=
          NULL);
    printf("%s\n", failures == 0 ? "stub: OK" : "stub: FAILED");
    return failures == 0 ? 0 : 1;
}
