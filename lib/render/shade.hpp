// render/shade.hpp — what one primary ray shows in each RenderMode: headlight shading, hard
// shadows, ambient occlusion, transparency with Beer–Lambert absorption and Fresnel reflection.
#pragma once
#include "render/intersect.hpp"
#include <Eigen/Core>
#include <vector>

namespace fluidray {
namespace detail {

// Per-frame shading constants derived from RenderConfig (lengths in model units).
struct ShadeParams {
    RenderMode mode = RenderMode::Opaque;
    bool colour_map = false; // effective: config asks for it and the model has an attribute
    Colormap colormap = Colormap::Viridis;
    float range_lo = 0.0f, range_hi = 1.0f;
    Eigen::Vector3d to_light{0, 1, 0}; // unit, towards the light
    Eigen::Vector3d sky_up{0, 1, 0};   // camera up: where the sky of reflections is
    Eigen::Vector3f surface_colour{0.35f, 0.55f, 0.85f};
    Eigen::Vector3f background{1, 1, 1};
    double h = 1.0;          // h_avg
    double ray_offset = 0.1; // secondary-ray origin offset along the normal
    double ao_distance = 8.0;
    int ao_samples = 16;
    double absorption = 0.5; // per unit length (already divided by h_avg)
    int max_bounces = 8;
    bool fast_occlusion = true;
    uint64_t seed = 7;
};

// Counters of one pixel's work, summed per thread.
struct PixelCounters {
    QueryCounters primary;
    uint64_t secondary_rays = 0;
    uint64_t full_pass_rays = 0;
};

// What one pixel gets.
struct PixelResult {
    Eigen::Vector3f colour{1, 1, 1};
    float depth = 0.0f; // +inf for a miss
    Eigen::Vector3f normal{0, 0, 0};
    uint64_t kernels = 0;
    int surface = -1; // what the primary ray met first: -1 nothing, 0 fluid, 1 + g triangle geometry g
};

// The nearest triangle along a primary ray (t = +inf without one).
struct TriangleHit {
    double t = 0.0;
    Eigen::Vector3d normal = Eigen::Vector3d::Zero();
    unsigned geom = 0;
};
TriangleHit primary_triangle(Tracer& tracer, const Eigen::Vector3d& org, const Eigen::Vector3d& dir);

// Shades the pixels pixel_id[l], l < count <= kPacket (a packet's primary rays from org along
// dir[l]), in the opaque, shadow and AO modes, given what each primary ray met: the triangle
// tri[l] and the surface hit[l] (Tracer::first_hit in [0, tri.t], with the normal, and the
// attribute when colour mapping). Their secondary rays go in packets; each pixel's result is
// the one it gets alone. Counts only the secondary rays.
void shade_surfaces(const ShadeParams& sp, Tracer& tracer, const Scene::Impl& scene, int count,
                    const Eigen::Vector3d& org, const Eigen::Vector3d* dir,
                    const uint64_t* pixel_id, const TriangleHit* tri, const SurfaceHit* hit,
                    PixelCounters& pc, PixelResult* out);

// Shades the primary ray org + t dir (model coordinates, unit dir) of pixel `pixel_id`.
PixelResult shade_pixel(const ShadeParams& sp, Tracer& tracer, const Scene::Impl& scene,
                        const Eigen::Vector3d& org, const Eigen::Vector3d& dir, uint64_t pixel_id,
                        std::vector<Crossing>& crossings, PixelCounters& pc);

} // namespace detail
} // namespace fluidray
