// render/gather.hpp — all-hit gathering through Embree user-geometry callbacks (paper
// Listings 1 and 2): per-ray context, per-thread kernel/event/interval buffers.
#pragma once
#include "render/scene.hpp"
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <vector>

namespace fluidray {
namespace detail {

// Kernels a ray touches, as structure-of-arrays so that the field sum vectorises. Along the
// ray the kernel argument is q^2(t) = C + A (t - tm)^2 (tm = closest approach, C = q^2 there):
// evaluating it near tm avoids the cancellation of the expanded quadratic in float.
// Capacity only grows: after warm-up no ray allocates.
template <typename Real> struct KernelList {
    std::vector<Real> tm, A, C, coeff, t_in, t_out;
    std::vector<uint32_t> id;
    uint32_t n = 0;

    KernelList() { grow(256); }
    void clear() { n = 0; }
    void grow(std::size_t cap) {
        tm.resize(cap);
        A.resize(cap);
        C.resize(cap);
        coeff.resize(cap);
        t_in.resize(cap);
        t_out.resize(cap);
        id.resize(cap);
    }
    // Capacities stay multiples of 4: the vectorised field sum reads whole groups of four.
    void ensure(std::size_t need) {
        if (need > tm.size()) grow((std::max(need, 2 * tm.size()) + 3) & ~std::size_t(3));
    }
    void push(Real tm_, Real A_, Real C_, Real coeff_, Real tin, Real tout, uint32_t id_) {
        ensure(n + 1);
        set(n++, tm_, A_, C_, coeff_, tin, tout, id_);
    }
    void set(uint32_t i, Real tm_, Real A_, Real C_, Real coeff_, Real tin, Real tout,
             uint32_t id_) {
        tm[i] = tm_;
        A[i] = A_;
        C[i] = C_;
        coeff[i] = coeff_;
        t_in[i] = tin;
        t_out[i] = tout;
        id[i] = id_;
    }
    void copy(uint32_t dst, const KernelList& src, uint32_t s) {
        set(dst, src.tm[s], src.A[s], src.C[s], src.coeff[s], src.t_in[s], src.t_out[s], src.id[s]);
    }
    void swap_entries(uint32_t i, uint32_t j) {
        std::swap(tm[i], tm[j]);
        std::swap(A[i], A[j]);
        std::swap(C[i], C[j]);
        std::swap(coeff[i], coeff[j]);
        std::swap(t_in[i], t_in[j]);
        std::swap(t_out[i], t_out[j]);
        std::swap(id[i], id[j]);
    }
};

// An entry event: where kernel `index` of the KernelList starts along the ray.
template <typename Real> struct Event {
    Real t;
    uint32_t index;
};

// Entry events kept sorted by insertion as they arrive (Listing 1, no culling); the exit
// lives with the kernel (t_out), which is all the active-list update needs.
template <typename Real> struct EventList {
    std::vector<Event<Real>> e;
    uint32_t n = 0;
    EventList() { e.resize(256); }
    void clear() { n = 0; }
    void insert(Real t, uint32_t index) {
        if (n == e.size()) e.resize(2 * e.size());
        // Binary search for the slot, then one memmove: cheaper than sorting afterwards for
        // the tens to hundreds of kernels a ray collects.
        uint32_t lo = 0, hi = n;
        while (lo < hi) {
            const uint32_t mid = (lo + hi) / 2;
            if (e[mid].t <= t)
                lo = mid + 1;
            else
                hi = mid;
        }
        std::memmove(e.data() + lo + 1, e.data() + lo, (n - lo) * sizeof(Event<Real>));
        e[lo] = {t, index};
        ++n;
    }
};

// Merged, sorted, disjoint inner-sphere intervals along a ray (Listing 2).
template <typename Real> struct IntervalList {
    struct Interval {
        Real a, b;
    };
    std::vector<Interval> v;
    uint32_t n = 0;
    IntervalList() { v.resize(64); }
    void clear() { n = 0; }
    void insert(Real a, Real b) {
        // First interval that ends at or after a, last one that starts at or before b: all of
        // those overlap [a, b] and collapse into one.
        uint32_t lo = 0;
        while (lo < n && v[lo].b < a)
            ++lo;
        uint32_t hi = lo;
        while (hi < n && v[hi].a <= b) {
            a = std::min(a, v[hi].a);
            b = std::max(b, v[hi].b);
            ++hi;
        }
        if (hi == lo) { // no overlap: insert
            if (n == v.size()) v.resize(2 * v.size());
            std::memmove(v.data() + lo + 1, v.data() + lo, (n - lo) * sizeof(Interval));
            v[lo] = {a, b};
            ++n;
        } else { // merge [lo, hi) into lo
            v[lo] = {a, b};
            std::memmove(v.data() + lo + 1, v.data() + hi, (n - hi) * sizeof(Interval));
            n -= hi - lo - 1;
        }
    }
};

// Per-thread scratch for one precision: gathered kernels, sorted events, intervals, and the
// active list of the sampling walk.
template <typename Real> struct GatherBuffers {
    KernelList<Real> hits;
    EventList<Real> events;
    IntervalList<Real> intervals;
    KernelList<Real> active;
};

// What the callbacks do for the current query.
enum class GatherMode : int {
    Culling = 0, // Listing 1 with offset culling: clamp tfar, store unsorted
    Sorted = 1,  // Listing 1 without culling: store, insert entry event sorted
    Spheres = 2, // Listing 2: merge inner intervals
};

// Width of the primary-ray packets (rtcIntersect8): 4x2 pixels.
constexpr int kPacket = 8;

// Extended Embree intersect context: Embree hands the pointer back to the callbacks.
struct RayContext {
    RTCIntersectContext ctx; // must stay first
    const Scene::Impl* scene = nullptr;
    GatherMode mode = GatherMode::Sorted;
    bool precise = false;      // double precision (reference mode)
    double org[3] = {0, 0, 0}; // ray in model coordinates; dir is unit length
    double dir[3] = {0, 0, 1};
    float orgf[3] = {0, 0, 0};
    float dirf[3] = {0, 0, 1};
    double offset = 0.0; // offset culling distance, model units
    GatherBuffers<float>* f = nullptr;
    GatherBuffers<double>* d = nullptr;
    // Packet queries (rtcIntersect8: culled windows of primary rays, float): lane l gathers
    // into lanes[l]; the rays themselves come from the packet.
    KernelList<float>* lanes[kPacket] = {};
};

// Embree callbacks (registered by Scene::Impl).
void ellipsoid_bounds_cb(const RTCBoundsFunctionArguments* args);
void ellipsoid_intersect_cb(const RTCIntersectFunctionNArguments* args);
void ellipsoid_occluded_cb(const RTCOccludedFunctionNArguments* args);
void sphere_bounds_cb(const RTCBoundsFunctionArguments* args);
void sphere_intersect_cb(const RTCIntersectFunctionNArguments* args);
void sphere_occluded_cb(const RTCOccludedFunctionNArguments* args);

} // namespace detail
} // namespace fluidray
