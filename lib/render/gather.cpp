// render/gather.cpp — Embree user-geometry callbacks: ray–ellipsoid and ray–sphere intervals
// collected all-hit into the per-ray context (paper Listings 1 and 2).
#include "render/gather.hpp"
#include <cmath>
#include <limits>

namespace fluidray {
namespace detail {
namespace {

inline RayContext& context_of(RTCIntersectContext* c) {
    return *reinterpret_cast<RayContext*>(c);
}

template <typename Real> inline const Real* ray_org(const RayContext& rc);
template <> inline const float* ray_org<float>(const RayContext& rc) {
    return rc.orgf;
}
template <> inline const double* ray_org<double>(const RayContext& rc) {
    return rc.org;
}
template <typename Real> inline const Real* ray_dir(const RayContext& rc);
template <> inline const float* ray_dir<float>(const RayContext& rc) {
    return rc.dirf;
}
template <> inline const double* ray_dir<double>(const RayContext& rc) {
    return rc.dir;
}

// Ray–ellipsoid: transform the ray by G into the unit sphere, |a + t b| = 1 with
// a = G (o - c), b = G d. Returns false when the ray misses.
template <typename Real>
inline bool ellipsoid_interval(const RayContext& rc, const KernelRecord& k, Real& tm, Real& A,
                               Real& C, Real& t0, Real& t1) {
    const Real* o = ray_org<Real>(rc);
    const Real* d = ray_dir<Real>(rc);
    const Real r0 = o[0] - Real(k.c[0]), r1 = o[1] - Real(k.c[1]), r2 = o[2] - Real(k.c[2]);
    const Real a0 = Real(k.G[0]) * r0 + Real(k.G[1]) * r1 + Real(k.G[2]) * r2;
    const Real a1 = Real(k.G[3]) * r0 + Real(k.G[4]) * r1 + Real(k.G[5]) * r2;
    const Real a2 = Real(k.G[6]) * r0 + Real(k.G[7]) * r1 + Real(k.G[8]) * r2;
    const Real b0 = Real(k.G[0]) * d[0] + Real(k.G[1]) * d[1] + Real(k.G[2]) * d[2];
    const Real b1 = Real(k.G[3]) * d[0] + Real(k.G[4]) * d[1] + Real(k.G[5]) * d[2];
    const Real b2 = Real(k.G[6]) * d[0] + Real(k.G[7]) * d[1] + Real(k.G[8]) * d[2];
    A = b0 * b0 + b1 * b1 + b2 * b2;
    if (!(A > Real(0))) return false;
    tm = -(a0 * b0 + a1 * b1 + a2 * b2) / A;
    // The kernel-space point of closest approach, formed explicitly: C = |a|^2 - (a.b)^2/A
    // would cancel catastrophically when the eye is far away.
    const Real c0 = a0 + tm * b0, c1 = a1 + tm * b1, c2 = a2 + tm * b2;
    C = c0 * c0 + c1 * c1 + c2 * c2;
    if (!(C < Real(1))) return false;
    const Real half = std::sqrt((Real(1) - C) / A);
    t0 = tm - half;
    t1 = tm + half;
    return true;
}

template <typename Real>
inline void gather_ellipsoid(RayContext& rc, GatherBuffers<Real>& B, uint32_t prim, float tnear,
                             float& tfar) {
    const KernelRecord& k = rc.scene->kernels[prim];
    Real tm, A, C, t0, t1;
    if (!ellipsoid_interval<Real>(rc, k, tm, A, C, t0, t1)) return;
    if (t1 < Real(tnear) || t0 > Real(tfar)) return; // behind the current end of the ray
    t0 = std::max(t0, Real(tnear));
    if (rc.mode == GatherMode::Culling) {
        // Offset culling: everything that can contribute within `offset` of the frontmost
        // entry still starts before the clamped end, so Embree keeps returning it.
        const float end = static_cast<float>(t0 + Real(rc.offset));
        if (end < tfar) tfar = end;
        B.hits.push(tm, A, C, Real(k.coeff), t0, t1, prim);
    } else {
        const uint32_t index = B.hits.n;
        B.hits.push(tm, A, C, Real(k.coeff), t0, t1, prim);
        B.events.insert(t0, index);
    }
}

template <typename Real>
inline bool sphere_interval(const RayContext& rc, const SphereRecord& s, Real& t0, Real& t1) {
    const Real* o = ray_org<Real>(rc);
    const Real* d = ray_dir<Real>(rc);
    const Real r0 = o[0] - Real(s.c[0]), r1 = o[1] - Real(s.c[1]), r2 = o[2] - Real(s.c[2]);
    const Real tm = -(r0 * d[0] + r1 * d[1] + r2 * d[2]); // d is unit length
    const Real c0 = r0 + tm * d[0], c1 = r1 + tm * d[1], c2 = r2 + tm * d[2];
    const Real disc = Real(s.r) * Real(s.r) - (c0 * c0 + c1 * c1 + c2 * c2);
    if (!(disc > Real(0))) return false;
    const Real half = std::sqrt(disc);
    t0 = tm - half;
    t1 = tm + half;
    return true;
}

} // namespace

void ellipsoid_bounds_cb(const RTCBoundsFunctionArguments* args) {
    const auto* scene = static_cast<const Scene::Impl*>(args->geometryUserPtr);
    const AABB& b = scene->kernel_bounds[args->primID];
    RTCBounds* o = args->bounds_o;
    o->lower_x = b.lo.x();
    o->lower_y = b.lo.y();
    o->lower_z = b.lo.z();
    o->upper_x = b.hi.x();
    o->upper_y = b.hi.y();
    o->upper_z = b.hi.z();
}

void ellipsoid_intersect_cb(const RTCIntersectFunctionNArguments* args) {
    if (!args->valid[0]) return;
    RayContext& rc = context_of(args->context);
    RTCRayHit* rh = reinterpret_cast<RTCRayHit*>(args->rayhit); // N == 1 (rtcIntersect1)
    if (rc.precise)
        gather_ellipsoid<double>(rc, *rc.d, args->primID, rh->ray.tnear, rh->ray.tfar);
    else
        gather_ellipsoid<float>(rc, *rc.f, args->primID, rh->ray.tnear, rh->ray.tfar);
}

void ellipsoid_occluded_cb(const RTCOccludedFunctionNArguments* args) {
    // Occlusion queries of the surface go through rtcIntersect1 with gathering; an
    // rtcOccluded1 on the ellipsoid scene would report a kernel, which is not a surface.
    (void)args;
}

void sphere_bounds_cb(const RTCBoundsFunctionArguments* args) {
    const auto* scene = static_cast<const Scene::Impl*>(args->geometryUserPtr);
    const SphereRecord& s = scene->inner[args->primID];
    RTCBounds* o = args->bounds_o;
    o->lower_x = s.c[0] - s.r;
    o->lower_y = s.c[1] - s.r;
    o->lower_z = s.c[2] - s.r;
    o->upper_x = s.c[0] + s.r;
    o->upper_y = s.c[1] + s.r;
    o->upper_z = s.c[2] + s.r;
}

void sphere_intersect_cb(const RTCIntersectFunctionNArguments* args) {
    if (!args->valid[0]) return;
    RayContext& rc = context_of(args->context);
    RTCRayHit* rh = reinterpret_cast<RTCRayHit*>(args->rayhit);
    const SphereRecord& s = rc.scene->inner[args->primID];
    const float tnear = rh->ray.tnear, tfar = rh->ray.tfar;
    if (rc.precise) {
        double t0, t1;
        if (!sphere_interval<double>(rc, s, t0, t1) || t1 < tnear || t0 > tfar) return;
        rc.d->intervals.insert(std::max(t0, double(tnear)), std::min(t1, double(tfar)));
    } else {
        float t0, t1;
        if (!sphere_interval<float>(rc, s, t0, t1) || t1 < tnear || t0 > tfar) return;
        rc.f->intervals.insert(std::max(t0, tnear), std::min(t1, tfar));
    }
}

void sphere_occluded_cb(const RTCOccludedFunctionNArguments* args) {
    if (!args->valid[0]) return;
    RayContext& rc = context_of(args->context);
    RTCRay* ray = reinterpret_cast<RTCRay*>(args->ray);
    const SphereRecord& s = rc.scene->inner[args->primID];
    float t0, t1;
    if (!sphere_interval<float>(rc, s, t0, t1)) return;
    if (t1 < ray->tnear || t0 > ray->tfar) return;
    ray->tfar = -std::numeric_limits<float>::infinity(); // any sphere hit terminates
}

} // namespace detail
} // namespace fluidray
