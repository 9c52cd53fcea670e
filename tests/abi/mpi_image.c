/* Under mpirun -np K: each rank owns a contiguous share of the same particles; the K-rank image
 * (halo or gather distribution, row bands, pixel gather) must be pixel-identical to the image
 * rank 0 renders alone on MPI_COMM_SELF, for a frame and for a re-render with another camera and
 * mode. Also: a failure on ranks 1.. reads as the exact same message on every rank (rank 1's),
 * and a frame with no particles on any rank gives the background. argv[1] names
 * config.distribution: auto (default), halo or gather. */
#include "fluidray/fluidray.h"
#include "particles.h"
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define W 72
#define H 40

static int failures = 0;
static int32_t distribution = FLUIDRAY_DISTRIBUTION_AUTO;

static fluidray_context make(MPI_Comm comm) {
    fluidray_config c;
    fluidray_context ctx = NULL;
    fluidray_config_init(&c);
    c.comm = (int32_t)MPI_Comm_c2f(comm);
    c.width = W;
    c.height = H;
    c.keep_image = 1;
    c.color_by = "pressure";
    c.mode = FLUIDRAY_MODE_SHADOWS;
    c.distribution = distribution;
    if (fluidray_context_create(&c, &ctx) != FLUIDRAY_SUCCESS) {
        printf("create: %s\n", fluidray_get_last_error(NULL));
        ++failures;
    }
    return ctx;
}

static void run(fluidray_context ctx, const fluidray_frame* f, int again, uint8_t* out) {
    const uint8_t* rgba = NULL;
    int32_t w = 0, h = 0;
    fluidray_status s;
    if (!again) {
        s = fluidray_execute(ctx, f);
    } else {
        const double eye[3] = {-4.0, 6.0, 9.0}, target[3] = {2.5, 1.0, 1.0}, up[3] = {0, 1, 0};
        fluidray_set_camera(ctx, eye, target, up, 50.0);
        fluidray_set_mode(ctx, FLUIDRAY_MODE_AO);
        s = fluidray_render_again(ctx);
    }
    if (s != FLUIDRAY_SUCCESS) {
        printf("%s: %s\n", again ? "render_again" : "execute", fluidray_get_last_error(ctx));
        ++failures;
        return;
    }
    if (out == NULL) return;
    if (fluidray_get_image(ctx, &rgba, &w, &h) != FLUIDRAY_SUCCESS || w != W || h != H) {
        printf("get_image: %s\n", fluidray_get_last_error(ctx));
        ++failures;
        return;
    }
    memcpy(out, rgba, 4 * W * H);
}

static int count_differences(const uint8_t* a, const uint8_t* b) {
    int i, d = 0;
    for (i = 0; i < W * H; ++i)
        if (memcmp(a + 4 * i, b + 4 * i, 4) != 0) ++d;
    return d;
}

int main(int argc, char** argv) {
    int rank = 0, size = 1, pass, total_failures = 0;
    test_particle* p = (test_particle*)malloc(sizeof(test_particle) * 14 * 9 * 7);
    static uint8_t many[2][4 * W * H], one[2][4 * W * H], skewed[4 * W * H], empty_many[4 * W * H];
    fluidray_frame frame;
    fluidray_attribute pressure;
    fluidray_context ctx;
    fluidray_info info;
    int64_t n, lo, hi;

    MPI_Init(&argc, &argv);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    if (argc > 1 && strcmp(argv[1], "halo") == 0) distribution = FLUIDRAY_DISTRIBUTION_HALO;
    else if (argc > 1 && strcmp(argv[1], "gather") == 0)
        distribution = FLUIDRAY_DISTRIBUTION_GATHER;
    else if (argc > 1 && strcmp(argv[1], "auto") != 0) {
        if (rank == 0) printf("unknown distribution '%s' (auto, halo or gather)\n", argv[1]);
        MPI_Finalize();
        return 2;
    }
    n = test_block(p, 14, 9, 7, 1.0);
    lo = n * rank / size;
    hi = n * (rank + 1) / size;

    /* K ranks, each with its share (no kinds: classified from the neighbourhood). */
    ctx = make(MPI_COMM_WORLD);
    test_frame(&frame, p + lo, hi - lo, &pressure, 0);
    frame.step = 1;
    for (pass = 0; pass < 2; ++pass)
        run(ctx, &frame, pass, rank == 0 ? many[pass] : NULL);
    fluidray_get_info(ctx, &info);
    if (info.size != size || info.last_particles != n) {
        printf("rank %d: info size %d particles %ld, expected %d and %ld\n", rank, (int)info.size,
               (long)info.last_particles, size, (long)n);
        ++failures;
    }
    if (rank == 0)
        printf("%d ranks: preprocess %.3f s, render %.3f s, gather %.4f s\n", size,
               info.preprocess_s, info.render_s, info.gather_s);
    fluidray_context_destroy(ctx);

    /* All particles on the last rank, the others pass no arrays at all (an empty slab). */
    ctx = make(MPI_COMM_WORLD);
    if (rank == size - 1) {
        test_frame(&frame, p, n, &pressure, 0);
    } else {
        fluidray_frame_init(&frame);
        frame.attribute_count = 0;
    }
    frame.step = 2;
    run(ctx, &frame, 0, rank == 0 ? skewed : NULL);
    fluidray_context_destroy(ctx);

    /* A failure on some ranks reads as one message on every rank: the lowest failing rank's,
     * with its number, and no image is produced; the context keeps working. */
    {
        char expected[256];
        const char* got;
        const float saved = p[lo + 3].x[1];
        fluidray_status st;
        ctx = make(MPI_COMM_WORLD);
        test_frame(&frame, p + lo, hi - lo, &pressure, 0);
        frame.step = 3;
        if (rank >= 1) p[lo + 3].x[1] = (float)(0.0 / 0.0); /* ranks 1.. fail, rank 1 first */
        st = fluidray_execute(ctx, &frame);
        got = fluidray_get_last_error(ctx);
        sprintf(expected,
                "fluidray_execute: rank 1: frame->position has a non-finite value at index 3 "
                "(component 1)");
        if (st != FLUIDRAY_ERROR_INVALID_ARGUMENT || strcmp(got, expected) != 0) {
            printf("rank %d: status %d, message '%s', expected '%s'\n", rank, (int)st, got,
                   expected);
            ++failures;
        }
        p[lo + 3].x[1] = saved;
        fluidray_get_info(ctx, &info);
        if (info.last_status != FLUIDRAY_ERROR_INVALID_ARGUMENT || info.frames_failed != 1) {
            printf("rank %d: info after the failure: last_status %d\n", rank,
                   (int)info.last_status);
            ++failures;
        }
        run(ctx, &frame, 0, NULL);
        /* No particles on any rank: SUCCESS and the background, as on one rank. */
        fluidray_frame_init(&frame);
        frame.step = 4;
        run(ctx, &frame, 0, rank == 0 ? empty_many : NULL);
        fluidray_context_destroy(ctx);
    }

    /* Rank 0 alone. */
    if (rank == 0) {
        ctx = make(MPI_COMM_SELF);
        test_frame(&frame, p, n, &pressure, 0);
        for (pass = 0; pass < 2; ++pass)
            run(ctx, &frame, pass, one[pass]);
        fluidray_context_destroy(ctx);
        for (pass = 0; pass < 2; ++pass) {
            const int d = count_differences(many[pass], one[pass]);
            printf("%s: %d of %d pixels differ between %d ranks and 1 rank\n",
                   pass == 0 ? "frame" : "render_again (ao)", d, W * H, size);
            if (d != 0) ++failures;
        }
        {
            int i, lit = 0;
            for (i = 0; i < W * H; ++i)
                if (memcmp(empty_many + 4 * i, one[0], 4) != 0) ++lit;
            printf("no particles on any rank: %d pixels differ from the background\n", lit);
            if (lit != 0) ++failures;
        }
        {
            const int d = count_differences(skewed, one[0]);
            int i, lit = 0;
            printf("all particles on rank %d: %d pixels differ\n", size - 1, d);
            if (d != 0) ++failures;
            for (i = 0; i < W * H; ++i)
                if (memcmp(one[0] + 4 * i, one[0], 4) != 0) ++lit;
            printf("%d of %d pixels differ from the background\n", lit, W * H);
            if (lit < W * H / 10) ++failures;
        }
    }
    MPI_Allreduce(&failures, &total_failures, 1, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
    free(p);
    MPI_Finalize();
    if (rank == 0) printf("%s\n", total_failures == 0 ? "mpi image: OK" : "mpi image: FAILED");
    return total_failures == 0 ? 0 : 1;
}
