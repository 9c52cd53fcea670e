// render/scene.hpp — Scene::Impl: the Embree device and the three Embree scenes (ellipsoids,
// inner spheres, triangles) built once per SurfaceModel, plus the packed per-kernel records.
#pragma once
#include "fluidray/render.hpp"
#include <embree3/rtcore.h>
#include <memory>
#include <vector>

namespace fluidray {
namespace detail {

// Everything the ellipsoid callback and the normal evaluation read for one thick kernel,
// packed into one cache line: centre, G (row-major), det(G)/rho, attribute.
struct alignas(64) KernelRecord {
    float c[3];
    float G[9];
    float coeff;
    float attribute;
    float pad[2];
};
static_assert(sizeof(KernelRecord) == 64, "one kernel per cache line");

// An inner sphere: centre and radius.
struct SphereRecord {
    float c[3];
    float r;
};

// Tight AABB of the ellipsoid {x : ||G (x - c)|| <= 1} (paper eq. 11): the half extent along
// axis k is the norm of row k of G^-1.
AABB ellipsoid_bounds(const Eigen::Vector3f& c, const Eigen::Matrix3f& G);

// The process-wide Embree device, shared by all scenes (created on first use).
std::shared_ptr<RTCDeviceTy> shared_device();

} // namespace detail

struct Scene::Impl {
    SurfaceModel model;
    std::shared_ptr<RTCDeviceTy> device;
    RTCScene ellipsoids = nullptr; // user geometry, one primitive per thick kernel
    RTCScene spheres = nullptr;    // user geometry, inner spheres; null without inner particles
    RTCScene triangles = nullptr;  // triangle meshes; null without meshes
    // Kernels and spheres in Morton order (primitive IDs index these, not the model).
    std::vector<detail::KernelRecord> kernels;
    std::vector<AABB> kernel_bounds;
    std::vector<detail::SphereRecord> inner;
    std::vector<Eigen::Vector3f> mesh_colour; // per triangle geometry ID
    bool has_attribute = false;
    float attribute_min = 0.0f, attribute_max = 1.0f;

    Impl(const SurfaceModel& m, const std::vector<TriangleMesh>& meshes, BuildQuality quality);
    ~Impl();
    Impl(const Impl&) = delete;
    Impl& operator=(const Impl&) = delete;
    void release();
};

} // namespace fluidray
