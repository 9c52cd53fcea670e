// render/gather.cpp — Embree user-geometry callbacks: ray–ellipsoid and ray–sphere intervals
// collected all-hit into the per-ray context (paper Listings 1 and 2).
#include "render/gather.hpp"
#include <cmath>
#if defined(__SSE2__)
#include <immintrin.h>
#endif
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

// Ray–ellipsoid: transform the ray o + t d by G into the unit sphere, |a + t b| = 1 with
// a = G (o - c), b = G d. Returns false when the ray misses.
template <typename Real>
inline bool ellipsoid_interval(const Real* o, const Real* d, const KernelRecord& k, Real& tm,
                               Real& A, Real& C, Real& t0, Real& t1) {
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
    if (!ellipsoid_interval<Real>(ray_org<Real>(rc), ray_dir<Real>(rc), k, tm, A, C, t0, t1))
        return;
    if (t1 < Real(tnear) || t0 > Real(tfar)) return; // behind the current end of the ray
    t0 = std::max(t0, Real(tnear));
    if (rc.mode == GatherMode::Culling) {
        const float end = static_cast<float>(t0 + Real(rc.offset));
        if (end < tfar) tfar = end;
        B.hits.push(tm, A, C, Real(k.coeff), t0, t1, prim);
    } else {
        const uint32_t index = B.hits.n;
        B.hits.push(tm, A, C, Real(k.coeff), t0, t1, prim);
        B.events.insert(t0, index);
    }
}

// A packet of N rays in Culling mode (float): one record load for every lane the leaf
// reaches, and ellipsoid_interval<float> four lanes at a time, operation for operation (so
// bit for bit, as long as nothing is contracted into FMA: the build passes -ffp-contract=off,
// since GCC contracts by default in C++ and clang within an expression); lane l gathers into
// rc.lanes[l] exactly as gather_ellipsoid does for a single ray.
inline void gather_packet(RayContext& rc, const RTCIntersectFunctionNArguments* args) {
    const KernelRecord& k = rc.scene->kernels[args->primID];
    const unsigned N = args->N;
    RTCRayN* ray = RTCRayHitN_RayN(args->rayhit, N);
    const float offset = static_cast<float>(rc.offset);
#if defined(__SSE2__)
    if (N % 4 == 0) {
        auto set = [](float v) { return _mm_set1_ps(v); };
        auto dot = [](__m128 x0, __m128 x1, __m128 x2, __m128 y0, __m128 y1, __m128 y2) {
            return _mm_add_ps(_mm_add_ps(_mm_mul_ps(x0, y0), _mm_mul_ps(x1, y1)), _mm_mul_ps(x2, y2));
        };
        const __m128 c0 = set(k.c[0]), c1 = set(k.c[1]), c2 = set(k.c[2]);
        const __m128 G0 = set(k.G[0]), G1 = set(k.G[1]), G2 = set(k.G[2]), G3 = set(k.G[3]),
                     G4 = set(k.G[4]), G5 = set(k.G[5]), G6 = set(k.G[6]), G7 = set(k.G[7]),
                     G8 = set(k.G[8]), one = set(1.0f), zero = _mm_setzero_ps();
        for (unsigned l0 = 0; l0 < N; l0 += 4) {
            const __m128i valid = _mm_loadu_si128(reinterpret_cast<const __m128i*>(args->valid + l0));
            if (_mm_movemask_ps(_mm_castsi128_ps(valid)) == 0) continue;
            const __m128 r0 = _mm_sub_ps(_mm_loadu_ps(&RTCRayN_org_x(ray, N, l0)), c0);
            const __m128 r1 = _mm_sub_ps(_mm_loadu_ps(&RTCRayN_org_y(ray, N, l0)), c1);
            const __m128 r2 = _mm_sub_ps(_mm_loadu_ps(&RTCRayN_org_z(ray, N, l0)), c2);
            const __m128 d0 = _mm_loadu_ps(&RTCRayN_dir_x(ray, N, l0));
            const __m128 d1 = _mm_loadu_ps(&RTCRayN_dir_y(ray, N, l0));
            const __m128 d2 = _mm_loadu_ps(&RTCRayN_dir_z(ray, N, l0));
            const __m128 a0 = dot(G0, G1, G2, r0, r1, r2), a1 = dot(G3, G4, G5, r0, r1, r2),
                         a2 = dot(G6, G7, G8, r0, r1, r2);
            const __m128 b0 = dot(G0, G1, G2, d0, d1, d2), b1 = dot(G3, G4, G5, d0, d1, d2),
                         b2 = dot(G6, G7, G8, d0, d1, d2);
            const __m128 A = dot(b0, b1, b2, b0, b1, b2);
            const __m128 tm = _mm_div_ps(_mm_xor_ps(dot(a0, a1, a2, b0, b1, b2), set(-0.0f)), A);
            const __m128 e0 = _mm_add_ps(a0, _mm_mul_ps(tm, b0)),
                         e1 = _mm_add_ps(a1, _mm_mul_ps(tm, b1)),
                         e2 = _mm_add_ps(a2, _mm_mul_ps(tm, b2));
            const __m128 C = dot(e0, e1, e2, e0, e1, e2);
            const __m128 half = _mm_sqrt_ps(_mm_div_ps(_mm_sub_ps(one, C), A));
            const __m128 t0 = _mm_sub_ps(tm, half), t1 = _mm_add_ps(tm, half);
            const __m128 tnear = _mm_loadu_ps(&RTCRayN_tnear(ray, N, l0));
            const __m128 tfar = _mm_loadu_ps(&RTCRayN_tfar(ray, N, l0));
            // The scalar tests: A > 0, C < 1, and neither t1 < tnear nor t0 > tfar.
            const __m128 keep = _mm_and_ps(
                _mm_and_ps(_mm_castsi128_ps(valid), _mm_and_ps(_mm_cmpgt_ps(A, zero), _mm_cmplt_ps(C, one))),
                _mm_and_ps(_mm_cmpnlt_ps(t1, tnear), _mm_cmpngt_ps(t0, tfar)));
            int bits = _mm_movemask_ps(keep);
            if (bits == 0) continue;
            alignas(16) float TM[4], AA[4], CC[4], T0[4], T1[4];
            _mm_store_ps(TM, tm);
            _mm_store_ps(AA, A);
            _mm_store_ps(CC, C);
            _mm_store_ps(T0, _mm_max_ps(t0, tnear));
            _mm_store_ps(T1, t1);
            for (; bits; bits &= bits - 1) {
                const unsigned j = unsigned(__builtin_ctz(unsigned(bits))), l = l0 + j;
                float& tf = RTCRayN_tfar(ray, N, l);
                const float end = T0[j] + offset;
                if (end < tf) tf = end;
                rc.lanes[l]->push(TM[j], AA[j], CC[j], k.coeff, T0[j], T1[j], args->primID);
            }
        }
        return;
    }
#endif
    for (unsigned l = 0; l < N; ++l) {
        if (!args->valid[l]) continue;
        const float o[3] = {RTCRayN_org_x(ray, N, l), RTCRayN_org_y(ray, N, l),
                            RTCRayN_org_z(ray, N, l)};
        const float d[3] = {RTCRayN_dir_x(ray, N, l), RTCRayN_dir_y(ray, N, l),
                            RTCRayN_dir_z(ray, N, l)};
        float tm, A, C, t0, t1;
        if (!ellipsoid_interval<float>(o, d, k, tm, A, C, t0, t1)) continue;
        const float tnear = RTCRayN_tnear(ray, N, l);
        float& tfar = RTCRayN_tfar(ray, N, l);
        if (t1 < tnear || t0 > tfar) continue;
        t0 = std::max(t0, tnear);
        const float end = t0 + offset;
        if (end < tfar) tfar = end;
        rc.lanes[l]->push(tm, A, C, k.coeff, t0, t1, args->primID);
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
    RayContext& rc = context_of(args->context);
    if (args->N > 1) {
        gather_packet(rc, args);
        return;
    }
    if (!args->valid[0]) return;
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
