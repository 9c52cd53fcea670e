// render/intersect.hpp — ray–surface intersection of the kernel field (paper Listing 3):
// culled first pass, full second pass with sorted events and inner intervals, value-weighted
// bisection, analytic normals; the cheap occlusion path; every crossing for transparency.
#pragma once
#include "render/gather.hpp"
#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

namespace fluidray {
namespace detail {

// Intersection knobs in model units (RenderConfig converts from units of h_avg).
struct IntersectParams {
    double step = 0.1;   // uniform sampling step
    double offset = 0.5; // offset culling distance; <= 0 disables the culled pass
    int bisection = 8;   // value-weighted bisection iterations (field evaluations)
    bool interval_skipping = true;
    bool precise = false; // double precision throughout (reference mode)
    float iso = 0.2f;
};

// The first surface hit along a ray.
struct SurfaceHit {
    bool hit = false;
    double t = 0.0;                                   // distance along the unit direction
    Eigen::Vector3d normal = Eigen::Vector3d::Zero(); // -grad(phi)/|grad(phi)|, outward
    float attribute = 0.0f;                           // interpolated, when asked for
};

// A crossing of the iso surface (transparent mode): entering = from below iso to above.
struct Crossing {
    double t = 0.0;
    bool entering = true;
    Eigen::Vector3d normal = Eigen::Vector3d::Zero(); // entering crossings only
    float attribute = 0.0f;
};

// Work done by the queries, for RenderStats.
struct QueryCounters {
    uint64_t kernels = 0; // kernels gathered
    uint64_t samples = 0; // field evaluations (sampling + bisection)
    uint64_t full_passes = 0;
};

// Per-thread tracer: owns the gathering buffers, so one per thread and reused for every ray.
class Tracer {
  public:
    Tracer(const Scene::Impl& scene, const IntersectParams& params);
    ~Tracer();
    Tracer(const Tracer&) = delete;
    Tracer& operator=(const Tracer&) = delete;

    const IntersectParams& params() const { return p_; }

    // First outside->inside crossing of the surface in [tnear, tfar] (model coordinates,
    // unit dir). With offset culling (params.offset > 0) culled windows run first.
    SurfaceHit first_hit(const Eigen::Vector3d& org, const Eigen::Vector3d& dir, double tnear,
                         double tfar, bool want_normal, bool want_attribute, QueryCounters& qc);

    // first_hit of a packet of rays org[l] + t dir[l], t in [0, tfar[l]], one per lane with
    // valid[l] (the others are ignored): the culled windows of all lanes go through one
    // rtcIntersect8 per round, so coherent rays share the traversal and each record load.
    // Lane l's result is first_hit's for that ray, bit for bit; its counters go to qc[l].
    void first_hits(const Eigen::Vector3d* org, const Eigen::Vector3d* dir, const bool* valid,
                    const double* tfar, bool want_normal, bool want_attribute, SurfaceHit* hit,
                    QueryCounters* qc);

    // surface_occluded of a packet of rays, as first_hits is first_hit's: occluded[l] is
    // surface_occluded's answer for lane l's ray, bit for bit.
    void surfaces_occluded(const Eigen::Vector3d* org, const Eigen::Vector3d* dir,
                           const bool* valid, const double* tfar, bool* occluded,
                           QueryCounters* qc);

    // Cheap occlusion by the surface: culled windows then full pass, no bisection, no normals,
    // no attributes, no intervals (call spheres_occluded first).
    bool surface_occluded(const Eigen::Vector3d& org, const Eigen::Vector3d& dir, double tnear,
                          double tfar, QueryCounters& qc);

    // Every crossing in [tnear, tfar] in order, up to max_crossings: one full pass (no
    // culling, sorted events, inner intervals skipped when inside).
    void crossings(const Eigen::Vector3d& org, const Eigen::Vector3d& dir, double tnear,
                   double tfar, int max_crossings, bool want_attribute, std::vector<Crossing>& out,
                   QueryCounters& qc);

    // Any inner sphere in [tnear, tfar] (rtcOccluded1 on the sphere scene).
    bool spheres_occluded(const Eigen::Vector3d& org, const Eigen::Vector3d& dir, double tnear,
                          double tfar);
    // Nearest triangle in [tnear, tfar]: returns t (or +inf), geometric normal and geometry.
    double triangle_hit(const Eigen::Vector3d& org, const Eigen::Vector3d& dir, double tnear,
                        double tfar, Eigen::Vector3d& normal, unsigned& geom);
    bool triangles_occluded(const Eigen::Vector3d& org, const Eigen::Vector3d& dir, double tnear,
                            double tfar);

  private:
    // The packet loop of first_hits (occlusion = false) and surfaces_occluded (true).
    void packet_windows(bool occlusion, const Eigen::Vector3d* org, const Eigen::Vector3d* dir,
                        const bool* valid, const double* tfar, bool want_normal,
                        bool want_attribute, SurfaceHit* hit, QueryCounters* qc);
    void set_ray(const Eigen::Vector3d& org, const Eigen::Vector3d& dir);
    const Scene::Impl& s_;
    IntersectParams p_;
    std::unique_ptr<GatherBuffers<float>> f_;
    std::unique_ptr<GatherBuffers<double>> d_;
    std::unique_ptr<GatherBuffers<float>> lanes_[kPacket]; // first_hits' culled windows
    RayContext rc_;
};

// Exit distance of a transparent ray: the first exiting crossing after the first entry
// (for tests). Returns false when the ray never enters or never leaves.
bool transparent_entry_exit(const Scene& scene, const Eigen::Vector3d& world_org,
                            const Eigen::Vector3d& dir, const IntersectParams& params,
                            double& entry, double& exit);

} // namespace detail
} // namespace fluidray
