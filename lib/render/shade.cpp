// render/shade.cpp — shading of one primary ray per RenderMode; secondary rays (shadow, AO) go
// through the cheap occlusion path unless config asks for the full one.
#include "render/shade.hpp"
#include "render/colormap.hpp"
#include <algorithm>
#include <cmath>
#include <limits>

namespace fluidray {
namespace detail {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// splitmix64: a tiny, well-mixed generator; seeded per pixel so images do not depend on the
// thread that renders a tile.
struct Rng {
    uint64_t s;
    uint64_t next() {
        uint64_t z = (s += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    double uniform() { return double(next() >> 11) * (1.0 / 9007199254740992.0); }
};

// Is anything (spheres, triangles, surface) in [0, tfar] along org + t dir?
bool occluded(const ShadeParams& sp, Tracer& tr, const Eigen::Vector3d& org,
              const Eigen::Vector3d& dir, double tfar, PixelCounters& pc) {
    ++pc.secondary_rays;
    QueryCounters qc;
    if (sp.fast_occlusion) {
        // Inner spheres first: any hit ends the query, and they sit inside the fluid.
        if (tr.spheres_occluded(org, dir, 0.0, tfar)) return true;
        if (tr.triangles_occluded(org, dir, 0.0, tfar)) return true;
        return tr.surface_occluded(org, dir, 0.0, tfar, qc);
    }
    if (tr.triangles_occluded(org, dir, 0.0, tfar)) return true;
    return tr.first_hit(org, dir, 0.0, tfar, false, false, qc).hit;
}

void basis(const Eigen::Vector3d& n, Eigen::Vector3d& t, Eigen::Vector3d& b) {
    // Frisvad / Duff et al. branchless orthonormal basis.
    const double sign = std::copysign(1.0, n.z());
    const double a = -1.0 / (sign + n.z());
    const double bb = n.x() * n.y() * a;
    t = Eigen::Vector3d(1.0 + sign * n.x() * n.x() * a, sign * bb, -sign * n.x());
    b = Eigen::Vector3d(bb, sign + n.y() * n.y() * a, -n.y());
}

// Fraction of cosine-weighted hemisphere directions not occluded within ao_distance;
// stratified over a sqrt(N) x sqrt(N) grid when N is a square.
double ambient_occlusion(const ShadeParams& sp, Tracer& tr, const Eigen::Vector3d& p,
                         const Eigen::Vector3d& n, Rng& rng, PixelCounters& pc) {
    if (sp.ao_samples <= 0) return 1.0;
    Eigen::Vector3d t, b;
    basis(n, t, b);
    const int m = static_cast<int>(std::lround(std::sqrt(double(sp.ao_samples))));
    const bool grid = m * m == sp.ao_samples;
    const Eigen::Vector3d org = p + sp.ray_offset * n;
    int open = 0;
    for (int k = 0; k < sp.ao_samples; ++k) {
        double u1 = rng.uniform(), u2 = rng.uniform();
        if (grid) {
            u1 = (k % m + u1) / m;
            u2 = (k / m + u2) / m;
        }
        const double r = std::sqrt(u1), phi = 2.0 * M_PI * u2;
        const Eigen::Vector3d d =
            (r * std::cos(phi) * t + r * std::sin(phi) * b + std::sqrt(std::max(0.0, 1.0 - u1)) * n)
                .normalized();
        if (!occluded(sp, tr, org, d, sp.ao_distance, pc)) ++open;
    }
    return double(open) / sp.ao_samples;
}

// Lit colour of an opaque surface point p with outward normal n seen along dir.
Eigen::Vector3f light(const ShadeParams& sp, Tracer& tr, const Eigen::Vector3d& p,
                      Eigen::Vector3d n, const Eigen::Vector3d& dir, const Eigen::Vector3f& base,
                      Rng& rng, PixelCounters& pc) {
    const Eigen::Vector3d v = -dir;
    if (n.dot(v) < 0) n = -n; // seen from behind (a ray that started inside): light the side we see
    if (sp.mode == RenderMode::Opaque || sp.mode == RenderMode::Transparent) {
        const double diff = std::max(0.0, n.dot(v)); // headlight
        const double spec = std::pow(diff, 40.0);
        return base * float(0.2 + 0.8 * diff) + Eigen::Vector3f::Constant(float(0.15 * spec));
    }
    const Eigen::Vector3d& l = sp.to_light;
    const double ndl = n.dot(l);
    double vis = 0.0;
    if (ndl > 0) vis = occluded(sp, tr, p + sp.ray_offset * n, l, kInf, pc) ? 0.0 : 1.0;
    const double spec = vis * std::pow(std::max(0.0, n.dot((l + v).normalized())), 40.0);
    double ambient = 0.3;
    if (sp.mode == RenderMode::AO) ambient = 0.45 * ambient_occlusion(sp, tr, p, n, rng, pc);
    return base * float(ambient + 0.7 * std::max(0.0, ndl) * vis) +
           Eigen::Vector3f::Constant(float(0.25 * spec));
}

Eigen::Vector3f environment(const ShadeParams& sp, const Eigen::Vector3d& r) {
    const float w = float(std::min(1.0, std::max(0.0, r.dot(sp.sky_up))));
    const Eigen::Vector3f sky(0.45f, 0.62f, 0.85f);
    return (1.0f - w) * sp.background + w * sky;
}

Eigen::Vector3f triangle_colour(const Scene::Impl& scene, const TriangleHit& tri) {
    return tri.geom < scene.mesh_colour.size() ? scene.mesh_colour[tri.geom]
                                               : Eigen::Vector3f(0.7f, 0.7f, 0.7f);
}

Eigen::Vector3f surface_base(const ShadeParams& sp, float attribute) {
    return sp.colour_map ? colormap(sp.colormap, attribute, sp.range_lo, sp.range_hi)
                         : sp.surface_colour;
}

} // namespace

TriangleHit primary_triangle(Tracer& tr, const Eigen::Vector3d& org, const Eigen::Vector3d& dir) {
    TriangleHit t;
    t.t = tr.triangle_hit(org, dir, 0.0, kInf, t.normal, t.geom);
    return t;
}

PixelResult shade_surface(const ShadeParams& sp, Tracer& tr, const Scene::Impl& scene,
                          const Eigen::Vector3d& org, const Eigen::Vector3d& dir,
                          uint64_t pixel_id, const TriangleHit& tri, const SurfaceHit& hit,
                          PixelCounters& pc) {
    PixelResult out;
    out.colour = sp.background;
    out.depth = std::numeric_limits<float>::infinity();
    Rng rng{sp.seed * 0x2545F4914F6CDD1Dull + pixel_id};
    if (hit.hit) {
        out.surface = 0;
        out.depth = float(hit.t);
        out.normal = hit.normal.cast<float>();
        out.colour = light(sp, tr, org + hit.t * dir, hit.normal, dir,
                           surface_base(sp, hit.attribute), rng, pc);
    } else if (std::isfinite(tri.t)) {
        out.surface = 1 + int(tri.geom);
        out.depth = float(tri.t);
        out.normal = tri.normal.cast<float>();
        out.colour = light(sp, tr, org + tri.t * dir, tri.normal, dir, triangle_colour(scene, tri),
                           rng, pc);
    }
    return out;
}

PixelResult shade_pixel(const ShadeParams& sp, Tracer& tr, const Scene::Impl& scene,
                        const Eigen::Vector3d& org, const Eigen::Vector3d& dir, uint64_t pixel_id,
                        std::vector<Crossing>& cs, PixelCounters& pc) {
    const TriangleHit tri = primary_triangle(tr, org, dir);
    QueryCounters& qc = pc.primary;
    const uint64_t k0 = qc.kernels, f0 = qc.full_passes;
    PixelResult out;
    if (sp.mode != RenderMode::Transparent) {
        const SurfaceHit hit = tr.first_hit(org, dir, 0.0, tri.t, true, sp.colour_map, qc);
        out = shade_surface(sp, tr, scene, org, dir, pixel_id, tri, hit, pc);
    } else {
        // One straight (refraction-free) ray carries every crossing: gathered once, walked
        // entry -> exit -> entry ... with the continuation starting just past each crossing.
        out.colour = sp.background;
        out.depth = std::numeric_limits<float>::infinity();
        tr.crossings(org, dir, 0.0, tri.t, 2 * std::max(1, sp.max_bounces), sp.colour_map, cs, qc);
        Eigen::Vector3f L = Eigen::Vector3f::Zero();
        float thr = 1.0f;
        bool first = true;
        int bounces = 0;
        const double t_end = std::isfinite(tri.t) ? tri.t : kInf;
        for (std::size_t i = 0; i < cs.size() && bounces < sp.max_bounces; ++i) {
            if (!cs[i].entering) continue;
            const Crossing& in = cs[i];
            double t_out = t_end;
            if (i + 1 < cs.size() && !cs[i + 1].entering) t_out = cs[i + 1].t;
            if (first) {
                out.depth = float(in.t);
                out.normal = in.normal.cast<float>();
                first = false;
            }
            Eigen::Vector3d n = in.normal;
            const double cosv = std::min(1.0, std::abs(n.dot(dir)));
            const double F0 = 0.02; // water at normal incidence
            const double F = F0 + (1.0 - F0) * std::pow(1.0 - cosv, 5.0);
            if (n.dot(dir) > 0) n = -n;
            const Eigen::Vector3d refl = dir - 2.0 * dir.dot(n) * n;
            const Eigen::Vector3f body = surface_base(sp, in.attribute) * float(0.35 + 0.65 * cosv);
            // No exit before the end of the ray: the body absorbs everything behind.
            const float T =
                std::isfinite(t_out) ? float(std::exp(-sp.absorption * (t_out - in.t))) : 0.0f;
            L += thr * (float(F) * environment(sp, refl) + float(1.0 - F) * (1.0f - T) * body);
            thr *= float(1.0 - F) * T;
            ++bounces;
            if (!std::isfinite(t_out)) break;
        }
        if (std::isfinite(tri.t)) {
            if (first) {
                out.depth = float(tri.t);
                out.normal = tri.normal.cast<float>();
            }
            Rng rng{sp.seed * 0x2545F4914F6CDD1Dull + pixel_id};
            L += thr * light(sp, tr, org + tri.t * dir, tri.normal, dir,
                             triangle_colour(scene, tri), rng, pc);
        } else {
            L += thr * sp.background;
        }
        out.colour = L;
    }
    out.kernels = qc.kernels - k0;
    pc.full_pass_rays += (qc.full_passes > f0) ? 1 : 0;
    return out;
}

} // namespace detail
} // namespace fluidray
