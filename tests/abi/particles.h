/* particles.h — a small block of fluid with a wavy top, as a solver would hold it (an array of
 * particle structs), for the C ABI tests; C99, header-only. */
#ifndef FLUIDRAY_TEST_PARTICLES_H
#define FLUIDRAY_TEST_PARTICLES_H

#include "fluidray/fluidray.h"
#include <math.h>
#include <stdint.h>
#include <stdlib.h>

/* One particle of the test solver; interleaved, so every view below is strided. */
typedef struct test_particle {
    float x[3];     /* position */
    float v[3];     /* velocity */
    double h;       /* smoothing length */
    int32_t kind;   /* fluidray_kind code */
    float pressure; /* an attribute for colour mapping */
} test_particle;

/* Fills nx * ny * nz particles at spacing 0.4 h (the paper's ideal spacing), dropping those
 * above a wavy top; returns how many were written (at most nx * ny * nz). */
static int64_t test_block(test_particle* out, int nx, int ny, int nz, double h) {
    const double dx = 0.4 * h;
    int64_t n = 0;
    int i, j, k;
    for (k = 0; k < nz; ++k)
        for (j = 0; j < ny; ++j)
            for (i = 0; i < nx; ++i) {
                const double x = i * dx, y = j * dx, z = k * dx;
                const double top = (ny - 1) * dx * (0.75 + 0.2 * sin(x / (nx * dx) * 6.2831853));
                test_particle* p;
                if (y > top) continue;
                p = &out[n++];
                p->x[0] = (float)x;
                p->x[1] = (float)y;
                p->x[2] = (float)z;
                p->v[0] = (float)(0.5 * sin(y));
                p->v[1] = (float)(-0.2 * x);
                p->v[2] = 0.0f;
                p->h = h;
                p->kind = (i == 0 || j == 0 || k == 0 || i == nx - 1 || k == nz - 1 || y + dx > top)
                              ? FLUIDRAY_KIND_FREE_SURFACE
                              : FLUIDRAY_KIND_INNER;
                p->pressure = (float)(top - y);
            }
    return n;
}

/* A packed-stride view of one member of test_particle. */
static fluidray_array test_view(const void* first, fluidray_type type, int32_t components) {
    fluidray_array a;
    a.data = first;
    a.type = type;
    a.components = components;
    a.stride = (int64_t)sizeof(test_particle);
    return a;
}

/* Points *frame at particles [0, n) of p with their positions, velocities, h, kinds and the
 * attribute "pressure" (stored in *pressure_attribute, which must outlive the frame). */
static void test_frame(fluidray_frame* frame, const test_particle* p, int64_t n,
                       fluidray_attribute* pressure_attribute, int with_kinds) {
    fluidray_frame_init(frame);
    frame->owned_count = n;
    frame->position = test_view(p[0].x, FLUIDRAY_TYPE_FLOAT32, 3);
    frame->velocity = test_view(p[0].v, FLUIDRAY_TYPE_FLOAT32, 3);
    frame->smoothing_length = test_view(&p[0].h, FLUIDRAY_TYPE_FLOAT64, 1);
    if (with_kinds) frame->kind = test_view(&p[0].kind, FLUIDRAY_TYPE_INT32, 1);
    pressure_attribute->name = "pressure";
    pressure_attribute->array = test_view(&p[0].pressure, FLUIDRAY_TYPE_FLOAT32, 1);
    frame->attributes = pressure_attribute;
    frame->attribute_count = 1;
}

#endif /* FLUIDRAY_TEST_PARTICLES_H */
