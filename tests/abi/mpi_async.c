/* Asynchronous frames and the frame server with several ranks, under mpirun -np 2. argv[1]:
 * "single" (MPI_Init): an async context is refused with FLUIDRAY_ERROR_MPI naming
 * MPI_THREAD_MULTIPLE, a synchronous one works; "multiple" (MPI_Init_thread with
 * MPI_THREAD_MULTIPLE): an async frame gives rank 0 the synchronous frame's image even though
 * every rank overwrites its arrays right after the call, and a served context has its endpoint
 * on rank 0 only and the same (empty) command on every rank. */
#include "fluidray/fluidray.h"
#include "particles.h"
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define W 48
#define H 32

static int failures = 0;

static void check(int ok, int rank, const char* what, fluidray_context ctx) {
    if (ok) return;
    printf("rank %d: %s failed: %s\n", rank, what, fluidray_get_last_error(ctx));
    ++failures;
}

static void config(fluidray_config* c, int async) {
    fluidray_config_init(c);
    c->comm = (int32_t)MPI_Comm_c2f(MPI_COMM_WORLD);
    c->width = W;
    c->height = H;
    c->threads = 1;
    c->keep_image = 1;
    c->color_by = "pressure";
    c->async = async;
}

/* Copies rank 0's image into out (W * H * 4 bytes); 0 when there is none. */
static int copy_image(fluidray_context ctx, uint8_t* out) {
    const uint8_t* rgba = NULL;
    int32_t w = 0, h = 0;
    if (fluidray_get_image(ctx, &rgba, &w, &h) != FLUIDRAY_SUCCESS || rgba == NULL || w != W ||
        h != H)
        return 0;
    memcpy(out, rgba, 4 * W * H);
    return 1;
}

/* Without MPI_THREAD_MULTIPLE the background thread could not call MPI: refused up front. */
static void single(int rank) {
    fluidray_config c;
    fluidray_context ctx = NULL;
    config(&c, 1);
    check(fluidray_context_create(&c, &ctx) == FLUIDRAY_ERROR_MPI && ctx == NULL, rank,
          "async create without MPI_THREAD_MULTIPLE", NULL);
    check(strstr(fluidray_get_last_error(NULL), "MPI_THREAD_MULTIPLE") != NULL, rank,
          "the message names MPI_THREAD_MULTIPLE", NULL);
    config(&c, 0);
    check(fluidray_context_create(&c, &ctx) == FLUIDRAY_SUCCESS, rank, "sync create", NULL);
    check(fluidray_wait(ctx) == FLUIDRAY_SUCCESS, rank, "wait", ctx);
    fluidray_context_destroy(ctx);
}

static void multiple(int rank, int size) {
    fluidray_config c;
    fluidray_context sync = NULL, async = NULL, served = NULL;
    fluidray_frame frame;
    fluidray_attribute pressure;
    fluidray_command command;
    fluidray_info info;
    const char* endpoint = NULL;
    test_particle* p = malloc(10 * 8 * 8 * sizeof *p);
    uint8_t* expected = malloc(4 * W * H);
    uint8_t* got = malloc(4 * W * H);
    int64_t n = test_block(p, 10, 8, 8, 1.0), begin = n * rank / size, end = n * (rank + 1) / size,
            i;

    /* Each rank owns a slab of the block. */
    test_frame(&frame, p + begin, end - begin, &pressure, 1);
    frame.step = 5;
    config(&c, 0);
    check(fluidray_context_create(&c, &sync) == FLUIDRAY_SUCCESS, rank, "sync create", NULL);
    config(&c, 1);
    check(fluidray_context_create(&c, &async) == FLUIDRAY_SUCCESS, rank, "async create", NULL);
    if (sync == NULL || async == NULL) return;
    check(fluidray_execute(sync, &frame) == FLUIDRAY_SUCCESS, rank, "sync execute", sync);
    check(fluidray_execute(async, &frame) == FLUIDRAY_SUCCESS, rank, "async execute", async);
    for (i = begin; i < end; ++i) { /* the solver's next step, at once */
        p[i].x[1] *= 0.5f;
        p[i].pressure = -p[i].pressure;
    }
    check(fluidray_wait(async) == FLUIDRAY_SUCCESS, rank, "wait", async);
    check(fluidray_get_info(async, &info) == FLUIDRAY_SUCCESS && info.async == 1 &&
              info.frames_rendered == 1 && info.last_particles == n,
          rank, "async info", async);
    if (rank == 0) {
        check(copy_image(sync, expected) && copy_image(async, got), rank, "images", async);
        check(memcmp(expected, got, 4 * W * H) == 0, rank, "async image == sync image", async);
    }
    fluidray_context_destroy(async);
    fluidray_context_destroy(sync);

    /* The server runs on rank 0; commands are rank 0's queue, the same on every rank. */
    config(&c, 0);
    c.serve_endpoint = "tcp://127.0.0.1:*";
    check(fluidray_context_create(&c, &served) == FLUIDRAY_SUCCESS, rank, "served create", NULL);
    if (served == NULL) return;
    check(fluidray_get_server_endpoint(served, &endpoint) == FLUIDRAY_SUCCESS, rank, "endpoint",
          served);
    check(rank == 0 ? strncmp(endpoint, "tcp://127.0.0.1:", 16) == 0 : endpoint[0] == '\0', rank,
          "endpoint on rank 0 only", served);
    check(fluidray_declare_parameter(served, "inflow", 0.0, 2.0, 1.0, NULL) == FLUIDRAY_SUCCESS,
          rank, "declare_parameter", served);
    check(fluidray_next_command(served, &command) == FLUIDRAY_SUCCESS &&
              command.kind == FLUIDRAY_COMMAND_NONE && command.seq == 0,
          rank, "next_command", served);
    fluidray_context_destroy(served);
    free(got);
    free(expected);
    free(p);
}

int main(int argc, char** argv) {
    int rank = 0, size = 1, provided = MPI_THREAD_SINGLE, all = 0;
    const int want_multiple = argc > 1 && strcmp(argv[1], "multiple") == 0;
    if (want_multiple)
        MPI_Init_thread(&argc, &argv, MPI_THREAD_MULTIPLE, &provided);
    else
        MPI_Init(&argc, &argv);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    if (want_multiple && provided < MPI_THREAD_MULTIPLE) {
        printf("rank %d: this MPI gives no MPI_THREAD_MULTIPLE (%d)\n", rank, provided);
        ++failures;
    } else if (want_multiple) {
        multiple(rank, size);
    } else {
        single(rank);
    }
    MPI_Allreduce(&failures, &all, 1, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
    if (rank == 0)
        printf("mpi async (%s, %d ranks): %s\n", argv[argc > 1 ? 1 : 0], size,
               all == 0 ? "OK" : "FAILED");
    MPI_Finalize();
    return all == 0 ? 0 : 1;
}
