// render/intersect.cpp — the two-pass surface intersection of paper Listing 3 over the gathered
// kernels, in float (default) or double (reference mode).
#include "render/intersect.hpp"
#include <algorithm>
#include <cmath>
#include <limits>
#if defined(__SSE2__)
#include <immintrin.h>
#endif

namespace fluidray {
namespace detail {
namespace {

// Adding and subtracting kGrid rounds |v| < 8 to a multiple of 2^-48 (see field<float>).
constexpr double kGrid = 24.0;
inline double on_grid(double v) {
    return (v + kGrid) - kGrid;
}

// phi(t) over kernels [0, n) of L: P(x) = 1 - x^3 (6x^2 - 15x + 10) = 1 - q2 x (6 q2 - 15 x + 10)
// with x = sqrt(q2), zero for q2 >= 1 (outside its [t_in, t_out] a kernel has q2 >= 1).
template <typename Real> inline Real field(const KernelList<Real>& L, uint32_t n, Real t) {
    Real sum = 0;
    for (uint32_t i = 0; i < n; ++i) {
        const Real s = t - L.tm[i];
        const Real q2 = std::min(L.C[i] + L.A[i] * s * s, Real(1));
        const Real x = std::sqrt(q2);
        sum += L.coeff[i] * (Real(1) - q2 * x * (Real(6) * q2 - Real(15) * x + Real(10)));
    }
    return sum;
}

#if defined(__SSE2__)
// The float field four kernels at a time. Written with intrinsics: GCC does not vectorise the
// loop above (sqrt may set errno, and the clamp becomes a branch) without -fno-math-errno
// -fno-trapping-math, which a pragma does not give it. KernelList capacities are multiples of
// 4, so the last group reads inside the arrays; its lanes >= n are masked out.
//
// The sum does not depend on the kernels' order: each contribution is rounded to a multiple
// of 2^-48 (adding and subtracting 24 = 1.5 * 2^4 in double), and such numbers add exactly in
// double while the sum stays below 32 (a contribution is at most coeff, <= 1 after preprocess,
// and a field is O(1); beyond, the sum is merely rounded as usual).
// The order in which Embree reports kernels depends on the other rays of a packet; with this
// sum a pixel's depth does not (tile size, regions, packets). The rounding, 1e-15, is far
// below float's.
template <> inline float field<float>(const KernelList<float>& L, uint32_t n, float t) {
    const __m128 one = _mm_set1_ps(1.0f), six = _mm_set1_ps(6.0f), fifteen = _mm_set1_ps(15.0f),
                 ten = _mm_set1_ps(10.0f), tt = _mm_set1_ps(t);
    const __m128d grid = _mm_set1_pd(kGrid);
    const __m128i count = _mm_set1_epi32(int(n));
    __m128i lane = _mm_setr_epi32(0, 1, 2, 3);
    __m128d acc_lo = _mm_setzero_pd(), acc_hi = _mm_setzero_pd();
    for (uint32_t i = 0; i < n; i += 4) {
        const __m128 s = _mm_sub_ps(tt, _mm_loadu_ps(&L.tm[i]));
        const __m128 q2 =
            _mm_add_ps(_mm_loadu_ps(&L.C[i]), _mm_mul_ps(_mm_mul_ps(_mm_loadu_ps(&L.A[i]), s), s));
        const __m128 live = _mm_and_ps(_mm_cmplt_ps(q2, one),
                                       _mm_castsi128_ps(_mm_cmplt_epi32(lane, count)));
        const __m128 qc = _mm_min_ps(q2, one);
        const __m128 x = _mm_sqrt_ps(qc);
        const __m128 poly = _mm_add_ps(_mm_sub_ps(_mm_mul_ps(six, qc), _mm_mul_ps(fifteen, x)), ten);
        const __m128 P = _mm_sub_ps(one, _mm_mul_ps(_mm_mul_ps(qc, x), poly));
        const __m128 c = _mm_and_ps(live, _mm_mul_ps(_mm_loadu_ps(&L.coeff[i]), P));
        const __m128d lo = _mm_cvtps_pd(c), hi = _mm_cvtps_pd(_mm_movehl_ps(c, c));
        acc_lo = _mm_add_pd(acc_lo, _mm_sub_pd(_mm_add_pd(lo, grid), grid));
        acc_hi = _mm_add_pd(acc_hi, _mm_sub_pd(_mm_add_pd(hi, grid), grid));
        lane = _mm_add_epi32(lane, _mm_set1_epi32(4));
    }
    const __m128d acc = _mm_add_pd(acc_lo, acc_hi);
    return float(_mm_cvtsd_f64(_mm_add_sd(acc, _mm_unpackhi_pd(acc, acc))));
}
#endif

// Value-weighted bisection (regula falsi with the Illinois fix, so that a retained end does
// not stall convergence). f(a), f(b) have opposite signs; `iters` field evaluations; returns
// the final interpolated root (0 iterations = linear interpolation of the bracket).
template <typename Real, typename F>
inline Real refine(F&& f, Real a, Real fa, Real b, Real fb, int iters, uint64_t& samples) {
    int side = 0;
    for (int i = 0; i < iters; ++i) {
        if (fb == fa) break;
        const Real c = (a * fb - b * fa) / (fb - fa);
        if (!(c > std::min(a, b) && c < std::max(a, b))) break; // converged to an end
        const Real fc = f(c);
        ++samples;
        if ((fc < 0) == (fb < 0)) {
            b = c;
            fb = fc;
            if (side == -1) fa *= Real(0.5);
            side = -1;
        } else if ((fc < 0) == (fa < 0)) {
            a = c;
            fa = fc;
            if (side == +1) fb *= Real(0.5);
            side = +1;
        } else {
            return c; // fc == 0 exactly
        }
    }
    if (fb == fa) return Real(0.5) * (a + b);
    const Real c = (a * fb - b * fa) / (fb - fa);
    return std::min(std::max(c, std::min(a, b)), std::max(a, b));
}

// Culled windows a ray may take before the full pass takes over: a bound, not a tuning knob
// (16 already leave no full-pass ray on bench_render_floor's close SPlisHSPlasH view).
constexpr int kMaxWindows = 64;

template <typename Real> struct Core {
    const Scene::Impl& s;
    const IntersectParams& p;
    RayContext& rc;
    GatherBuffers<Real>& B;
    Real o[3], d[3];
    Real step, iso;

    Core(const Scene::Impl& s_, const IntersectParams& p_, RayContext& rc_, GatherBuffers<Real>& b_)
        : s(s_), p(p_), rc(rc_), B(b_) {
        for (int a = 0; a < 3; ++a) {
            o[a] = Real(rc.org[a]);
            d[a] = Real(rc.dir[a]);
        }
        step = Real(p.step);
        iso = Real(p.iso);
    }

    // All-hit gathering of the ellipsoids in [tnear, tfar]; returns the ray's end after it
    // (the culling window end in Culling mode).
    float gather(GatherMode mode, float tnear, float tfar) {
        B.hits.clear();
        B.events.clear();
        if (!s.ellipsoids) return tfar;
        rc.mode = mode;
        RTCRayHit rh;
        rh.ray.org_x = rc.orgf[0];
        rh.ray.org_y = rc.orgf[1];
        rh.ray.org_z = rc.orgf[2];
        rh.ray.dir_x = rc.dirf[0];
        rh.ray.dir_y = rc.dirf[1];
        rh.ray.dir_z = rc.dirf[2];
        rh.ray.tnear = tnear;
        rh.ray.tfar = tfar;
        rh.ray.time = 0.0f;
        rh.ray.mask = ~0u;
        rh.ray.id = 0;
        rh.ray.flags = 0;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(s.ellipsoids, &rc.ctx, &rh);
        return rh.ray.tfar;
    }

    void gather_spheres(Real t0, Real t1) {
        B.intervals.clear();
        if (!s.spheres || !p.interval_skipping || !(t1 > t0)) return;
        rc.mode = GatherMode::Spheres;
        RTCRayHit rh;
        rh.ray.org_x = rc.orgf[0];
        rh.ray.org_y = rc.orgf[1];
        rh.ray.org_z = rc.orgf[2];
        rh.ray.dir_x = rc.dirf[0];
        rh.ray.dir_y = rc.dirf[1];
        rh.ray.dir_z = rc.dirf[2];
        rh.ray.tnear = static_cast<float>(t0);
        rh.ray.tfar = static_cast<float>(t1);
        rh.ray.time = 0.0f;
        rh.ray.mask = ~0u;
        rh.ray.id = 0;
        rh.ray.flags = 0;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(s.spheres, &rc.ctx, &rh);
    }

    // Analytic normal (n = -grad phi / |grad phi|, grad of P(|G r|) = P'(q) G^T G r / q) and
    // the contribution-weighted attribute at ray parameter t over kernels [0, n) of L.
    // The sums are rounded term by term as in field<float> (the gradient in units of 1/h_avg,
    // the attribute over its range), so that they too do not depend on the kernels' order.
    void surface_props(const KernelList<Real>& L, uint32_t n, Real t, bool want_attr,
                       Eigen::Vector3d& normal, float& attr) const {
        const Real px = o[0] + t * d[0], py = o[1] + t * d[1], pz = o[2] + t * d[2];
        const double h = double(s.model.h_avg);
        const double a_lo = s.attribute_min, a_range = double(s.attribute_max) - a_lo;
        const double a_scale = a_range > 0 ? 1.0 / a_range : 0.0;
        double g0 = 0, g1 = 0, g2 = 0, wsum = 0, asum = 0;
        for (uint32_t i = 0; i < n; ++i) {
            const KernelRecord& k = s.kernels[L.id[i]];
            const Real r0 = px - Real(k.c[0]), r1 = py - Real(k.c[1]), r2 = pz - Real(k.c[2]);
            const Real u0 = Real(k.G[0]) * r0 + Real(k.G[1]) * r1 + Real(k.G[2]) * r2;
            const Real u1 = Real(k.G[3]) * r0 + Real(k.G[4]) * r1 + Real(k.G[5]) * r2;
            const Real u2 = Real(k.G[6]) * r0 + Real(k.G[7]) * r1 + Real(k.G[8]) * r2;
            const Real q2 = u0 * u0 + u1 * u1 + u2 * u2;
            if (!(q2 < Real(1))) continue;
            const Real q = std::sqrt(q2);
            if (q > Real(0)) {
                // P'(q)/q = -30 q (q - 1)^2
                const Real s_ = Real(k.coeff) * Real(-30) * q * (q - Real(1)) * (q - Real(1));
                g0 += on_grid(h * (s_ * (Real(k.G[0]) * u0 + Real(k.G[3]) * u1 + Real(k.G[6]) * u2)));
                g1 += on_grid(h * (s_ * (Real(k.G[1]) * u0 + Real(k.G[4]) * u1 + Real(k.G[7]) * u2)));
                g2 += on_grid(h * (s_ * (Real(k.G[2]) * u0 + Real(k.G[5]) * u1 + Real(k.G[8]) * u2)));
            }
            if (want_attr) {
                const double w = double(k.coeff) * kernel_profile(double(q));
                wsum += on_grid(w);
                asum += on_grid(w * ((double(k.attribute) - a_lo) * a_scale));
            }
        }
        const double gn = std::sqrt(g0 * g0 + g1 * g1 + g2 * g2);
        if (gn > 0)
            normal = Eigen::Vector3d(-g0 / gn, -g1 / gn, -g2 / gn);
        else
            normal = Eigen::Vector3d(-double(d[0]), -double(d[1]), -double(d[2]));
        attr = wsum > 0 ? float(a_lo + asum / wsum * a_range) : 0.0f;
    }

    enum class Pass1 { NoKernels, Hit, NotFound };

    // One culled window (Listing 3's 1st pass): gather from tnear with offset culling and
    // sample from the first entry to entry + offset over the unsorted kernels. A window holds
    // every kernel that overlaps it, also those that entered before tnear, so the next window
    // can start at the last sample, t_resume.
    Pass1 culled_pass(Real tnear, Real tfar, int iters, bool want_normal, bool want_attr,
                      SurfaceHit& hit, Real& t_resume, QueryCounters& qc) {
        rc.offset = p.offset;
        const float wend = gather(GatherMode::Culling, float(tnear), float(tfar));
        return culled_window(wend, iters, want_normal, want_attr, hit, t_resume, qc);
    }

    // The sampling of a window whose kernels B.hits holds (gathered up to wend).
    Pass1 culled_window(float wend, int iters, bool want_normal, bool want_attr, SurfaceHit& hit,
                        Real& t_resume, QueryCounters& qc) {
        const uint32_t n = B.hits.n;
        qc.kernels += n;
        if (n == 0) return Pass1::NoKernels;
        Real t_first = B.hits.t_in[0];
        for (uint32_t i = 1; i < n; ++i)
            t_first = std::min(t_first, B.hits.t_in[i]);
        const double span = (double(wend) - double(t_first)) / double(step);
        const int K = span > 0 ? int(std::floor(span + 1e-4)) : 0;
        Real t0 = t_first, f0 = field(B.hits, n, t0) - iso;
        ++qc.samples;
        for (int k = 1; k <= K; ++k) {
            const Real t1 = t_first + Real(k) * step;
            const Real f1 = field(B.hits, n, t1) - iso;
            ++qc.samples;
            if (f0 < 0 && f1 >= 0) {
                auto f = [&](Real x) { return field(B.hits, n, x) - iso; };
                const Real th = refine(f, t0, f0, t1, f1, iters, qc.samples);
                hit.hit = true;
                hit.t = double(th);
                if (want_normal || want_attr)
                    surface_props(B.hits, n, th, want_attr, hit.normal, hit.attribute);
                return Pass1::Hit;
            }
            t0 = t1;
            f0 = f1;
        }
        t_resume = t0;
        return Pass1::NotFound;
    }

    // Culled windows one after the other until a crossing, the last kernel, or kMaxWindows
    // (then t_resume is where the full pass takes over). A ray whose frontmost kernels do
    // not reach iso (spray in front of the bulk, grazing sheets) moves on by one window,
    // gathering the few kernels there instead of every kernel behind it.
    Pass1 culled_windows(Real tnear, Real tfar, int iters, bool want_normal, bool want_attr,
                         SurfaceHit& hit, Real& t_resume, QueryCounters& qc) {
        Real t = tnear;
        for (int w = 0; w < kMaxWindows; ++w) {
            Real tr = t;
            const Pass1 r = culled_pass(t, tfar, iters, want_normal, want_attr, hit, tr, qc);
            if (r != Pass1::NotFound) return r;
            if (!(tr > t)) break; // a window shorter than one step: no progress
            t = tr;
        }
        t_resume = t;
        return Pass1::NotFound;
    }

    // Sampling over the sorted events from t_start to the last exit: the active list is
    // updated at each step, inner intervals are jumped over while inside, and with nothing
    // contributing the walk jumps to the next entry. on_cross(ta, fa, tb, fb, entering, n)
    // sees a sign change of phi - iso in [ta, tb], kernels [0, n) of B.active covering it;
    // it returns false to stop.
    template <typename OnCross>
    void walk(Real t_start, Real t_end, bool use_intervals, OnCross&& on_cross, QueryCounters& qc) {
        const KernelList<Real>& H = B.hits;
        const EventList<Real>& E = B.events;
        KernelList<Real>& L = B.active;
        L.ensure(H.n);
        uint32_t next = 0, n_alive = 0, n_recent = 0;
        // Kernels that left in (t_prev, t] stay behind the alive ones as "recent": they still
        // contribute to the bracket the bisection refines.
        auto step_to = [&](Real t) {
            n_recent = 0;
            while (next < E.n && E.e[next].t <= t)
                L.copy(n_alive++, H, E.e[next++].index);
            for (uint32_t i = 0; i < n_alive;) {
                if (L.t_out[i] < t) {
                    --n_alive;
                    L.swap_entries(i, n_alive);
                    ++n_recent;
                } else {
                    ++i;
                }
            }
        };
        const IntervalList<Real>& I = B.intervals;
        uint32_t iv = 0;
        Real t = t_start;
        step_to(t);
        Real f = field(L, n_alive, t) - iso;
        ++qc.samples;
        bool inside = f >= 0;
        for (;;) {
            Real tn;
            if (n_alive == 0 && !inside) { // nothing contributes: jump to the next entry
                if (next >= E.n) break;
                tn = std::max(t + step, E.e[next].t);
            } else {
                tn = t + step;
            }
            if (tn > t_end) {
                if (t >= t_end) break;
                tn = t_end;
            }
            if (use_intervals) {
                while (iv < I.n && I.v[iv].b < t)
                    ++iv;
                if (iv < I.n) {
                    const Real a = I.v[iv].a, b = I.v[iv].b;
                    if (inside) {
                        if (a <= tn && tn < b) tn = std::min(b, t_end); // skip the inside segment
                    } else if (t < a && a < tn) {
                        tn = a; // the surface lies before the interval: bracket it there
                    }
                }
            }
            if (!(tn > t)) break; // no progress possible in this precision
            step_to(tn);
            const Real fn = field(L, n_alive, tn) - iso;
            ++qc.samples;
            if ((fn >= 0) != inside) {
                if (!on_cross(t, f, tn, fn, !inside, n_alive + n_recent)) return;
            }
            inside = fn >= 0;
            t = tn;
            f = fn;
        }
    }

    // Full (2nd) pass: gather without culling and walk. Returns false when nothing was
    // gathered. t_start < 0 starts at the first entry event.
    template <typename OnCross>
    bool full_pass(Real tnear, Real tfar, Real t_start, bool use_intervals, OnCross&& on_cross,
                   QueryCounters& qc) {
        gather(GatherMode::Sorted, float(tnear), float(tfar));
        const uint32_t n = B.hits.n;
        qc.kernels += n;
        if (n == 0) return false;
        Real t_end = B.hits.t_out[0];
        for (uint32_t i = 1; i < n; ++i)
            t_end = std::max(t_end, B.hits.t_out[i]);
        t_end = std::min(t_end, tfar);
        if (t_start < B.events.e[0].t) t_start = B.events.e[0].t;
        if (use_intervals)
            gather_spheres(t_start, t_end);
        else
            B.intervals.clear();
        walk(t_start, t_end, use_intervals && B.intervals.n > 0, on_cross, qc);
        return true;
    }

    SurfaceHit first_hit(Real tnear, Real tfar, bool want_normal, bool want_attr,
                         QueryCounters& qc) {
        SurfaceHit hit;
        Real t_resume = -std::numeric_limits<Real>::infinity();
        if (p.offset > 0) {
            const Pass1 r = culled_windows(tnear, tfar, p.bisection, want_normal, want_attr, hit,
                                           t_resume, qc);
            if (r != Pass1::NotFound) return hit;
        }
        full_first_hit(tnear, tfar, t_resume, want_normal, want_attr, hit, qc);
        return hit;
    }

    // first_hit's full pass from t_resume (-inf: from the first entry).
    void full_first_hit(Real tnear, Real tfar, Real t_resume, bool want_normal, bool want_attr,
                        SurfaceHit& hit, QueryCounters& qc) {
        ++qc.full_passes;
        auto on_cross = [&](Real ta, Real fa, Real tb, Real fb, bool entering, uint32_t nk) {
            if (!entering) return true; // the ray started inside: look for the next entry
            auto f = [&](Real x) { return field(B.active, nk, x) - iso; };
            const Real th = refine(f, ta, fa, tb, fb, p.bisection, qc.samples);
            hit.hit = true;
            hit.t = double(th);
            if (want_normal || want_attr)
                surface_props(B.active, nk, th, want_attr, hit.normal, hit.attribute);
            return false;
        };
        full_pass(tnear, tfar, t_resume, p.interval_skipping, on_cross, qc);
    }

    bool occluded(Real tnear, Real tfar, QueryCounters& qc) {
        SurfaceHit hit;
        Real t_resume = -std::numeric_limits<Real>::infinity();
        if (p.offset > 0) {
            // The crossing alone answers the query: no bisection, normals or attributes.
            const Pass1 r = culled_windows(tnear, tfar, 0, false, false, hit, t_resume, qc);
            if (r == Pass1::Hit) return true;
            if (r == Pass1::NoKernels) return false;
        }
        return full_occluded(tnear, tfar, t_resume, qc);
    }

    // occluded's full pass from t_resume (-inf: from the first entry).
    bool full_occluded(Real tnear, Real tfar, Real t_resume, QueryCounters& qc) {
        ++qc.full_passes;
        bool occ = false;
        auto on_cross = [&](Real, Real, Real, Real, bool entering, uint32_t) {
            if (!entering) return true;
            occ = true;
            return false;
        };
        full_pass(tnear, tfar, t_resume, false, on_cross, qc);
        return occ;
    }

    void crossings(Real tnear, Real tfar, int max_crossings, bool want_attr,
                   std::vector<Crossing>& out, QueryCounters& qc) {
        ++qc.full_passes;
        auto on_cross = [&](Real ta, Real fa, Real tb, Real fb, bool entering, uint32_t nk) {
            auto f = [&](Real x) { return field(B.active, nk, x) - iso; };
            Crossing c;
            const Real th = refine(f, ta, fa, tb, fb, p.bisection, qc.samples);
            c.t = double(th);
            c.entering = entering;
            if (entering) surface_props(B.active, nk, th, want_attr, c.normal, c.attribute);
            out.push_back(c);
            return int(out.size()) < max_crossings;
        };
        full_pass(tnear, tfar, -std::numeric_limits<Real>::infinity(), p.interval_skipping,
                  on_cross, qc);
    }
};

void init_ray(RTCRay& r, const RayContext& rc, double tnear, double tfar) {
    r.org_x = rc.orgf[0];
    r.org_y = rc.orgf[1];
    r.org_z = rc.orgf[2];
    r.dir_x = rc.dirf[0];
    r.dir_y = rc.dirf[1];
    r.dir_z = rc.dirf[2];
    r.tnear = static_cast<float>(tnear);
    r.tfar = static_cast<float>(std::min(tfar, double(std::numeric_limits<float>::max())));
    r.time = 0.0f;
    r.mask = ~0u;
    r.id = 0;
    r.flags = 0;
}

float clamp_far(double t) {
    return static_cast<float>(std::min(t, double(std::numeric_limits<float>::max())));
}

} // namespace

Tracer::Tracer(const Scene::Impl& scene, const IntersectParams& params)
    : s_(scene), p_(params), f_(std::make_unique<GatherBuffers<float>>()),
      d_(std::make_unique<GatherBuffers<double>>()) {
    rtcInitIntersectContext(&rc_.ctx);
    rc_.scene = &s_;
    rc_.precise = p_.precise;
    rc_.f = f_.get();
    rc_.d = d_.get();
    for (int l = 0; l < kPacket; ++l) {
        lanes_[l] = std::make_unique<GatherBuffers<float>>();
        rc_.lanes[l] = &lanes_[l]->hits;
    }
}

void Tracer::first_hits(const Eigen::Vector3d* org, const Eigen::Vector3d* dir, const bool* valid,
                        const double* tfar, bool want_normal, bool want_attribute,
                        SurfaceHit* hit, QueryCounters* qc) {
    packet_windows(false, org, dir, valid, tfar, want_normal, want_attribute, hit, qc);
}

void Tracer::surfaces_occluded(const Eigen::Vector3d* org, const Eigen::Vector3d* dir,
                               const bool* valid, const double* tfar, bool* occluded,
                               QueryCounters* qc) {
    SurfaceHit hit[kPacket];
    packet_windows(true, org, dir, valid, tfar, false, false, hit, qc);
    for (int l = 0; l < kPacket; ++l)
        occluded[l] = valid[l] && hit[l].hit;
}

void Tracer::packet_windows(bool occlusion, const Eigen::Vector3d* org, const Eigen::Vector3d* dir,
                            const bool* valid, const double* tfar, bool want_normal,
                            bool want_attribute, SurfaceHit* hit, QueryCounters* qc) {
    bool active[kPacket];
    int any_valid = -1;
    for (int l = 0; l < kPacket; ++l) {
        hit[l] = SurfaceHit();
        active[l] = valid[l];
        if (valid[l] && any_valid < 0) any_valid = l;
    }
    if (any_valid < 0) return;
    if (p_.precise || !(p_.offset > 0) || !s_.ellipsoids) { // no culled windows: ray by ray
        for (int l = 0; l < kPacket; ++l) {
            if (!valid[l]) continue;
            if (occlusion)
                hit[l].hit = surface_occluded(org[l], dir[l], 0.0, tfar[l], qc[l]);
            else
                hit[l] = first_hit(org[l], dir[l], 0.0, tfar[l], want_normal, want_attribute, qc[l]);
        }
        return;
    }
    // Culled windows of all lanes at once (one rtcIntersect8 per round); a lane leaves when it
    // finds its crossing or runs out of kernels, and takes the full pass alone when its
    // windows run out, as first_hit and surface_occluded do. Occlusion needs the crossing
    // alone: no bisection, normals or attributes.
    const int iters = occlusion ? 0 : p_.bisection;
    float t_start[kPacket], t_far[kPacket];
    bool full[kPacket] = {};
    for (int l = 0; l < kPacket; ++l) {
        t_start[l] = 0.0f;
        t_far[l] = clamp_far(tfar[valid[l] ? l : any_valid]);
    }
    rc_.mode = GatherMode::Culling;
    rc_.offset = p_.offset;
    for (int w = 0; w < kMaxWindows; ++w) {
        alignas(32) int vmask[kPacket];
        RTCRayHit8 rh;
        bool any = false;
        for (int l = 0; l < kPacket; ++l) {
            vmask[l] = active[l] ? -1 : 0;
            any |= active[l];
            const int k = valid[l] ? l : any_valid; // inactive lanes: any valid ray, masked
            rh.ray.org_x[l] = float(org[k].x());
            rh.ray.org_y[l] = float(org[k].y());
            rh.ray.org_z[l] = float(org[k].z());
            rh.ray.dir_x[l] = float(dir[k].x());
            rh.ray.dir_y[l] = float(dir[k].y());
            rh.ray.dir_z[l] = float(dir[k].z());
            rh.ray.tnear[l] = t_start[l];
            rh.ray.tfar[l] = t_far[l];
            rh.ray.time[l] = 0.0f;
            rh.ray.mask[l] = ~0u;
            rh.ray.id[l] = 0;
            rh.ray.flags[l] = 0;
            rh.hit.geomID[l] = RTC_INVALID_GEOMETRY_ID;
            rh.hit.instID[0][l] = RTC_INVALID_GEOMETRY_ID;
            lanes_[l]->hits.clear();
        }
        if (!any) break;
        rc_.ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
        rtcIntersect8(vmask, s_.ellipsoids, &rc_.ctx, &rh);
        rc_.ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
        for (int l = 0; l < kPacket; ++l) {
            if (!active[l]) continue;
            set_ray(org[l], dir[l]);
            Core<float> c(s_, p_, rc_, *lanes_[l]);
            float tr = t_start[l];
            const auto r = c.culled_window(rh.ray.tfar[l], iters, want_normal, want_attribute,
                                           hit[l], tr, qc[l]);
            if (r != Core<float>::Pass1::NotFound) {
                active[l] = false;
            } else if (!(tr > t_start[l])) { // a window shorter than one step: no progress
                active[l] = false;
                full[l] = true;
            } else {
                t_start[l] = tr;
            }
        }
    }
    for (int l = 0; l < kPacket; ++l) {
        if (!full[l] && !active[l]) continue;
        set_ray(org[l], dir[l]);
        Core<float> c(s_, p_, rc_, *f_);
        if (occlusion)
            hit[l].hit = c.full_occluded(0.0f, t_far[l], t_start[l], qc[l]);
        else
            c.full_first_hit(0.0f, t_far[l], t_start[l], want_normal, want_attribute, hit[l], qc[l]);
    }
}

Tracer::~Tracer() = default;

void Tracer::set_ray(const Eigen::Vector3d& org, const Eigen::Vector3d& dir) {
    for (int a = 0; a < 3; ++a) {
        rc_.org[a] = org[a];
        rc_.dir[a] = dir[a];
        rc_.orgf[a] = static_cast<float>(org[a]);
        rc_.dirf[a] = static_cast<float>(dir[a]);
    }
}

SurfaceHit Tracer::first_hit(const Eigen::Vector3d& org, const Eigen::Vector3d& dir, double tnear,
                             double tfar, bool want_normal, bool want_attribute,
                             QueryCounters& qc) {
    set_ray(org, dir);
    if (p_.precise) {
        Core<double> c(s_, p_, rc_, *d_);
        return c.first_hit(tnear, clamp_far(tfar), want_normal, want_attribute, qc);
    }
    Core<float> c(s_, p_, rc_, *f_);
    return c.first_hit(float(tnear), clamp_far(tfar), want_normal, want_attribute, qc);
}

bool Tracer::surface_occluded(const Eigen::Vector3d& org, const Eigen::Vector3d& dir, double tnear,
                              double tfar, QueryCounters& qc) {
    set_ray(org, dir);
    if (p_.precise) {
        Core<double> c(s_, p_, rc_, *d_);
        return c.occluded(tnear, clamp_far(tfar), qc);
    }
    Core<float> c(s_, p_, rc_, *f_);
    return c.occluded(float(tnear), clamp_far(tfar), qc);
}

void Tracer::crossings(const Eigen::Vector3d& org, const Eigen::Vector3d& dir, double tnear,
                       double tfar, int max_crossings, bool want_attribute,
                       std::vector<Crossing>& out, QueryCounters& qc) {
    out.clear();
    if (max_crossings <= 0) return;
    set_ray(org, dir);
    if (p_.precise) {
        Core<double> c(s_, p_, rc_, *d_);
        c.crossings(tnear, clamp_far(tfar), max_crossings, want_attribute, out, qc);
        return;
    }
    Core<float> c(s_, p_, rc_, *f_);
    c.crossings(float(tnear), clamp_far(tfar), max_crossings, want_attribute, out, qc);
}

bool Tracer::spheres_occluded(const Eigen::Vector3d& org, const Eigen::Vector3d& dir, double tnear,
                              double tfar) {
    if (!s_.spheres) return false;
    set_ray(org, dir);
    RTCRay r;
    init_ray(r, rc_, tnear, tfar);
    rtcOccluded1(s_.spheres, &rc_.ctx, &r);
    return r.tfar < 0.0f;
}

double Tracer::triangle_hit(const Eigen::Vector3d& org, const Eigen::Vector3d& dir, double tnear,
                            double tfar, Eigen::Vector3d& normal, unsigned& geom) {
    if (!s_.triangles) return std::numeric_limits<double>::infinity();
    set_ray(org, dir);
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRayHit rh;
    init_ray(rh.ray, rc_, tnear, tfar);
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(s_.triangles, &ctx, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::numeric_limits<double>::infinity();
    normal = Eigen::Vector3d(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z).normalized();
    if (normal.dot(dir) > 0) normal = -normal; // face the ray
    geom = rh.hit.geomID;
    return rh.ray.tfar;
}

bool Tracer::triangles_occluded(const Eigen::Vector3d& org, const Eigen::Vector3d& dir,
                                double tnear, double tfar) {
    if (!s_.triangles) return false;
    set_ray(org, dir);
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRay r;
    init_ray(r, rc_, tnear, tfar);
    rtcOccluded1(s_.triangles, &ctx, &r);
    return r.tfar < 0.0f;
}

bool transparent_entry_exit(const Scene& scene, const Eigen::Vector3d& world_org,
                            const Eigen::Vector3d& dir, const IntersectParams& params,
                            double& entry, double& exit) {
    Tracer tracer(scene.impl(), params);
    std::vector<Crossing> cs;
    QueryCounters qc;
    const Eigen::Vector3d org = world_org - scene.model().origin;
    tracer.crossings(org, dir.normalized(), 0.0, std::numeric_limits<double>::infinity(), 64, false,
                     cs, qc);
    for (std::size_t i = 0; i < cs.size(); ++i) {
        if (!cs[i].entering) continue;
        for (std::size_t j = i + 1; j < cs.size(); ++j) {
            if (!cs[j].entering) {
                entry = cs[i].t;
                exit = cs[j].t;
                return true;
            }
        }
        return false;
    }
    return false;
}

} // namespace detail
} // namespace fluidray
