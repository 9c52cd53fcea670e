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

// Is anything (spheres, triangles, surface) in [0, tfar] along org[l] + t dir[l]? For the
// lanes l < count with want[l]: a packet of secondary rays (shadow rays to one light, one AO
// sample per pixel), the surface tested for all lanes at once (Tracer::surfaces_occluded, ray
// by ray what surface_occluded answers), the spheres and triangles ray by ray before it.
void occluded(const ShadeParams& sp, Tracer& tr, int count, const bool* want,
              const Eigen::Vector3d* org, const Eigen::Vector3d* dir, double tfar, bool* occ,
              PixelCounters& pc) {
    bool todo[kPacket] = {};
    double far[kPacket];
    bool any = false;
    for (int l = 0; l < kPacket; ++l) {
        occ[l] = false;
        far[l] = tfar;
        if (l >= count || !want[l]) continue;
        ++pc.secondary_rays;
        if (!sp.fast_occlusion) {
            QueryCounters qc;
            occ[l] = tr.triangles_occluded(org[l], dir[l], 0.0, tfar) ||
                     tr.first_hit(org[l], dir[l], 0.0, tfar, false, false, qc).hit;
            continue;
        }
        // Inner spheres first: any hit ends the query, and they sit inside the fluid.
        if (tr.spheres_occluded(org[l], dir[l], 0.0, tfar) ||
            tr.triangles_occluded(org[l], dir[l], 0.0, tfar)) {
            occ[l] = true;
            continue;
        }
        todo[l] = any = true;
    }
    if (!any) return;
    QueryCounters qc[kPacket];
    bool surf[kPacket];
    tr.surfaces_occluded(org, dir, todo, far, surf, qc);
    for (int l = 0; l < kPacket; ++l)
        if (todo[l]) occ[l] = surf[l];
}

void basis(const Eigen::Vector3d& n, Eigen::Vector3d& t, Eigen::Vector3d& b) {
    // Frisvad / Duff et al. branchless orthonormal basis.
    const double sign = std::copysign(1.0, n.z());
    const double a = -1.0 / (sign + n.z());
    const double bb = n.x() * n.y() * a;
    t = Eigen::Vector3d(1.0 + sign * n.x() * n.x() * a, sign * bb, -sign * n.x());
    b = Eigen::Vector3d(bb, sign + n.y() * n.y() * a, -n.y());
}

// A surface point to light: p with outward normal n, seen along dir, of colour base; its
// pixel's generator draws the AO directions.
struct LitPoint {
    Eigen::Vector3d p, n, dir;
    Eigen::Vector3f base;
    Rng* rng;
};

// Lit colours of the points q[l], l < count (a packet's, or one): headlight shading in the
// opaque and transparent modes; hard shadows from the light, and with AO the fraction of
// ao_samples cosine-weighted hemisphere directions not occluded within ao_distance (stratified
// over a sqrt(N) x sqrt(N) grid when N is a square), each round of secondary rays one packet.
// Lane l's colour is the one its point gets alone.
void light(const ShadeParams& sp, Tracer& tr, int count, LitPoint* q, Eigen::Vector3f* colour,
           PixelCounters& pc) {
    for (int l = 0; l < count; ++l) {
        const Eigen::Vector3d v = -q[l].dir;
        if (q[l].n.dot(v) < 0) q[l].n = -q[l].n; // seen from behind (a ray that started inside): light the side we see
    }
    if (sp.mode == RenderMode::Opaque || sp.mode == RenderMode::Transparent) {
        for (int l = 0; l < count; ++l) {
            const double diff = std::max(0.0, q[l].n.dot(-q[l].dir)); // headlight
            const double spec = std::pow(diff, 40.0);
            colour[l] = q[l].base * float(0.2 + 0.8 * diff) + Eigen::Vector3f::Constant(float(0.15 * spec));
        }
        return;
    }
    const Eigen::Vector3d& to_light = sp.to_light;
    Eigen::Vector3d org[kPacket], dir[kPacket];
    bool want[kPacket] = {}, occ[kPacket];
    for (int l = 0; l < count; ++l) {
        org[l] = q[l].p + sp.ray_offset * q[l].n;
        dir[l] = to_light;
        want[l] = q[l].n.dot(to_light) > 0;
    }
    occluded(sp, tr, count, want, org, dir, kInf, occ, pc);
    double vis[kPacket];
    for (int l = 0; l < count; ++l)
        vis[l] = want[l] && !occ[l] ? 1.0 : 0.0;
    int open[kPacket] = {};
    const bool ao = sp.mode == RenderMode::AO && sp.ao_samples > 0;
    if (ao) {
        Eigen::Vector3d t[kPacket], b[kPacket];
        for (int l = 0; l < count; ++l) {
            basis(q[l].n, t[l], b[l]);
            want[l] = true;
        }
        const int m = static_cast<int>(std::lround(std::sqrt(double(sp.ao_samples))));
        const bool grid = m * m == sp.ao_samples;
        for (int k = 0; k < sp.ao_samples; ++k) {
            for (int l = 0; l < count; ++l) {
                double u1 = q[l].rng->uniform(), u2 = q[l].rng->uniform();
                if (grid) {
                    u1 = (k % m + u1) / m;
                    u2 = (k / m + u2) / m;
                }
                const double r = std::sqrt(u1), phi = 2.0 * M_PI * u2;
                dir[l] = (r * std::cos(phi) * t[l] + r * std::sin(phi) * b[l] +
                          std::sqrt(std::max(0.0, 1.0 - u1)) * q[l].n)
                             .normalized();
            }
            occluded(sp, tr, count, want, org, dir, sp.ao_distance, occ, pc);
            for (int l = 0; l < count; ++l)
                open[l] += occ[l] ? 0 : 1;
        }
    }
    for (int l = 0; l < count; ++l) {
        const Eigen::Vector3d& n = q[l].n;
        const double ndl = n.dot(to_light);
        const double spec =
            vis[l] * std::pow(std::max(0.0, n.dot((to_light - q[l].dir).normalized())), 40.0);
        const double ambient = ao ? 0.45 * double(open[l]) / sp.ao_samples
                                  : sp.mode == RenderMode::AO ? 0.45 : 0.3;
        colour[l] = q[l].base * float(ambient + 0.7 * std::max(0.0, ndl) * vis[l]) +
                    Eigen::Vector3f::Constant(float(0.25 * spec));
    }
}

// One point alone.
Eigen::Vector3f light(const ShadeParams& sp, Tracer& tr, const Eigen::Vector3d& p,
                      const Eigen::Vector3d& n, const Eigen::Vector3d& dir,
                      const Eigen::Vector3f& base, Rng& rng, PixelCounters& pc) {
    LitPoint q{p, n, dir, base, &rng};
    Eigen::Vector3f c;
    light(sp, tr, 1, &q, &c, pc);
    return c;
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

void shade_surfaces(const ShadeParams& sp, Tracer& tr, const Scene::Impl& scene, int count,
                    const Eigen::Vector3d& org, const Eigen::Vector3d* dir,
                    const uint64_t* pixel_id, const TriangleHit* tri, const SurfaceHit* hit,
                    PixelCounters& pc, PixelResult* out) {
    Rng rng[kPacket];
    LitPoint q[kPacket];
    int lane[kPacket], n = 0; // q[i] lights lane[i]
    for (int l = 0; l < count; ++l) {
        PixelResult& o = out[l];
        o = PixelResult();
        o.colour = sp.background;
        o.depth = std::numeric_limits<float>::infinity();
        rng[l] = Rng{sp.seed * 0x2545F4914F6CDD1Dull + pixel_id[l]};
        if (hit[l].hit) {
            o.surface = 0;
            o.depth = float(hit[l].t);
            o.normal = hit[l].normal.cast<float>();
            q[n] = {org + hit[l].t * dir[l], hit[l].normal, dir[l],
                    surface_base(sp, hit[l].attribute), &rng[l]};
        } else if (std::isfinite(tri[l].t)) {
            o.surface = 1 + int(tri[l].geom);
            o.depth = float(tri[l].t);
            o.normal = tri[l].normal.cast<float>();
            q[n] = {org + tri[l].t * dir[l], tri[l].normal, dir[l], triangle_colour(scene, tri[l]),
                    &rng[l]};
        } else {
            continue;
        }
        lane[n++] = l;
    }
    Eigen::Vector3f colour[kPacket];
    light(sp, tr, n, q, colour, pc);
    for (int i = 0; i < n; ++i)
        out[lane[i]].colour = colour[i];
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
        shade_surfaces(sp, tr, scene, 1, org, &dir, &pixel_id, &tri, &hit, pc, &out);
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
