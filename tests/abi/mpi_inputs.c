/* Inputs of issue 7 that need several ranks, under mpirun -np K (1 or 2). A frame with no
 * particles on any rank is a drained tank, not an error (docs/ABI.md): fluidray_execute returns
 * SUCCESS on every rank and rank 0 gets an image of background only; a following frame with
 * particles renders normally, and an empty frame after it is empty again. All particles at one
 * point, split over the ranks (coincident across ranks, so each rank's halo holds copies at its
 * own particles' position), give the image rank 0 renders alone, and so do ghosts given by
 * global id (particle_id), whose unknown and repeated ids fail on every rank. argv[1] names
 * config.distribution: auto (default), halo or gather. */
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
    printf("rank %d: %s failed: %s\n", rank, what, ctx ? fluidray_get_last_error(ctx) : "");
    ++failures;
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

/* Pixels of rank 0's image that are not the white background; -1 when there is no image. */
static long covered(fluidray_context ctx) {
    const uint8_t* rgba = NULL;
    int32_t w = 0, h = 0;
    long n = 0;
    int32_t k;
    if (fluidray_get_image(ctx, &rgba, &w, &h) != FLUIDRAY_SUCCESS || rgba == NULL || w != W ||
        h != H)
        return -1;
    for (k = 0; k < W * H; ++k)
        n += rgba[4 * k] != 255 || rgba[4 * k + 1] != 255 || rgba[4 * k + 2] != 255 ||
             rgba[4 * k + 3] != 255;
    return n;
}

int main(int argc, char** argv) {
    int rank = 0, size = 1;
    fluidray_config c;
    fluidray_context ctx = NULL;
    fluidray_frame empty, full;
    fluidray_attribute pressure;
    fluidray_info info;
    test_particle* p = malloc(8 * 8 * 8 * sizeof *p);
    int64_t n;
    MPI_Init(&argc, &argv);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);

    fluidray_config_init(&c);
    c.comm = (int32_t)MPI_Comm_c2f(MPI_COMM_WORLD);
    c.width = W;
    c.height = H;
    c.keep_image = 1;
    c.threads = 1;
    c.color_by = "pressure"; /* an empty rank need not pass the attribute */
    if (argc > 1 && strcmp(argv[1], "halo") == 0) c.distribution = FLUIDRAY_DISTRIBUTION_HALO;
    if (argc > 1 && strcmp(argv[1], "gather") == 0) c.distribution = FLUIDRAY_DISTRIBUTION_GATHER;
    check(fluidray_context_create(&c, &ctx) == FLUIDRAY_SUCCESS, rank, "create", NULL);
    if (ctx == NULL) {
        MPI_Finalize();
        return 1;
    }

    /* 1. Nothing anywhere: success, a background image on rank 0, counters say 0 particles. */
    fluidray_frame_init(&empty);
    empty.step = 10;
    check(fluidray_execute(ctx, &empty) == FLUIDRAY_SUCCESS, rank, "empty execute", ctx);
    if (rank == 0) check(covered(ctx) == 0, rank, "empty image", ctx);
    check(fluidray_get_info(ctx, &info) == FLUIDRAY_SUCCESS && info.last_particles == 0 &&
              info.last_step == 10 && info.last_status == FLUIDRAY_SUCCESS,
          rank, "info after the empty frame", ctx);

    /* 2. Particles on rank 0 only (the others still empty): a real image. */
    n = test_block(p, 8, 8, 8, 1.0);
    test_frame(&full, p, n, &pressure, 1);
    full.step = 11;
    check(fluidray_execute(ctx, rank == 0 ? &full : &empty) == FLUIDRAY_SUCCESS, rank,
          "execute with particles", ctx);
    if (rank == 0) check(covered(ctx) > 100, rank, "image with particles", ctx);

    /* 3. Drained again: empty image, not the previous one. */
    empty.step = 12;
    check(fluidray_execute(ctx, &empty) == FLUIDRAY_SUCCESS, rank, "second empty execute", ctx);
    if (rank == 0) check(covered(ctx) == 0, rank, "second empty image", ctx);

    /* 4. All particles at one point, rank r owning every size-th of them. */
    {
        test_particle* q = malloc(40 * sizeof *q);
        test_particle* mine = malloc(40 * sizeof *mine);
        static uint8_t split[4 * W * H], alone[4 * W * H];
        int64_t k, count = 0;
        for (k = 0; k < 40; ++k) {
            q[k] = p[k];
            q[k].x[0] = 1.0f;
            q[k].x[1] = 2.0f;
            q[k].x[2] = 3.0f;
            if (k % size == rank) mine[count++] = q[k];
        }
        test_frame(&full, mine, count, &pressure, 1);
        full.step = 13;
        check(fluidray_execute(ctx, &full) == FLUIDRAY_SUCCESS, rank, "coincident execute", ctx);
        if (rank == 0) {
            fluidray_context self = NULL;
            c.comm = (int32_t)MPI_Comm_c2f(MPI_COMM_SELF);
            check(copy_image(ctx, split), rank, "coincident image", ctx);
            check(fluidray_context_create(&c, &self) == FLUIDRAY_SUCCESS, rank, "self create",
                  NULL);
            test_frame(&full, q, 40, &pressure, 1);
            check(self != NULL && fluidray_execute(self, &full) == FLUIDRAY_SUCCESS &&
                      copy_image(self, alone),
                  rank, "coincident on one rank", self);
            check(covered(self) > 50, rank, "coincident surface", self);
            check(memcmp(split, alone, sizeof split) == 0, rank, "coincident split = alone", self);
            if (self) fluidray_context_destroy(self);
        }
        free(q);
        free(mine);
    }

    /* 5. Ghosts by global id (particle_id, API 0.6) on the halo path: rank r owns every
     * size-th particle and holds all the others as ghosts, each with its id, no owners. The
     * image is the one rank 0 renders alone; an unknown id or an id owned twice fails on every
     * rank, naming the rank that finds it. */
    n = test_block(p, 8, 8, 8, 1.0);
    {
        test_particle* lay = malloc((size_t)n * sizeof *lay);
        int64_t* ids = malloc((size_t)n * sizeof *ids);
        static uint8_t split[4 * W * H], alone[4 * W * H];
        int64_t k, count = 0, at;
        fluidray_status s;
        for (k = 0; k < n; ++k)
            if (k % size == rank) lay[count] = p[k], ids[count++] = k;
        at = count;
        for (k = 0; k < n; ++k)
            if (k % size != rank) lay[at] = p[k], ids[at++] = k;
        check(fluidray_set_distribution(ctx, FLUIDRAY_DISTRIBUTION_HALO) == FLUIDRAY_SUCCESS,
              rank, "halo distribution", ctx);
        test_frame(&full, lay, n, &pressure, 1);
        full.owned_count = count;
        full.ghost_count = n - count;
        full.particle_id.data = ids;
        full.particle_id.type = FLUIDRAY_TYPE_INT64;
        full.particle_id.components = 1;
        full.step = 14;
        check(fluidray_execute(ctx, &full) == FLUIDRAY_SUCCESS, rank, "ghosts by id", ctx);
        if (rank == 0) {
            fluidray_context self = NULL;
            fluidray_frame whole;
            c.comm = (int32_t)MPI_Comm_c2f(MPI_COMM_SELF);
            check(copy_image(ctx, split), rank, "ghosts by id image", ctx);
            check(fluidray_context_create(&c, &self) == FLUIDRAY_SUCCESS, rank, "self create",
                  NULL);
            test_frame(&whole, p, n, &pressure, 1);
            check(self != NULL && fluidray_execute(self, &whole) == FLUIDRAY_SUCCESS &&
                      copy_image(self, alone),
                  rank, "the whole block on one rank", self);
            check(memcmp(split, alone, sizeof split) == 0, rank, "ghosts by id = alone", self);
            if (self) fluidray_context_destroy(self);
        }
        if (size > 1) {
            char want[64];
            const char* message;
            /* The last rank's first ghost names an id nobody owns. */
            if (rank == size - 1) ids[count] = (int64_t)1 << 40;
            s = fluidray_execute(ctx, &full);
            message = fluidray_get_last_error(ctx);
            snprintf(want, sizeof want, "rank %d: ", size - 1);
            check(s == FLUIDRAY_ERROR_INVALID_ARGUMENT && strstr(message, want) != NULL &&
                      strstr(message, "particle_id is 1099511627776 at ghost 0") != NULL &&
                      strstr(message, "but no rank owns a particle with that id") != NULL,
                  rank, "an unknown ghost id is refused on every rank", NULL);
            if (s != FLUIDRAY_ERROR_INVALID_ARGUMENT || strstr(message, want) == NULL)
                printf("rank %d: status %d: %s\n", rank, (int)s, message);
            /* The last rank's owned particle 0 takes the id of rank 0's particle 0 (and that
             * rank passes no ghosts, else its own check sees a ghost with an owned id). */
            if (rank == size - 1) {
                ids[0] = 0;
                full.ghost_count = 0;
            }
            s = fluidray_execute(ctx, &full);
            message = fluidray_get_last_error(ctx);
            check(s == FLUIDRAY_ERROR_INVALID_ARGUMENT && strstr(message, "rank 0: ") != NULL &&
                      strstr(message, "with that id too: ids are distinct") != NULL,
                  rank, "an id owned twice is refused on every rank", NULL);
            if (s != FLUIDRAY_ERROR_INVALID_ARGUMENT || strstr(message, "rank 0: ") == NULL)
                printf("rank %d: status %d: %s\n", rank, (int)s, message);
        }
        free(lay);
        free(ids);
    }

    fluidray_context_destroy(ctx);
    free(p);
    MPI_Allreduce(MPI_IN_PLACE, &failures, 1, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
    if (rank == 0) printf("mpi_inputs on %d rank(s): %d failure(s)\n", size, failures);
    MPI_Finalize();
    return failures == 0 ? 0 : 1;
}
