// render/scene.cpp — builds the Embree scenes of a SurfaceModel once (ellipsoids, inner spheres,
// triangles) after validating the model; camera and mode changes reuse them.
#include "render/scene.hpp"
#include "fluidray/error.hpp"
#include "render/gather.hpp"
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <mutex>
#include <string>

namespace fluidray {
namespace detail {
namespace {

thread_local std::string embree_last_error;

void embree_error(void*, RTCError code, const char* str) {
    embree_last_error = "Embree error " + std::to_string(static_cast<int>(code)) + ": " +
                        (str ? str : "(no message)");
}

void check_device(RTCDevice device, const char* what) {
    const RTCError e = rtcGetDeviceError(device);
    if (e != RTC_ERROR_NONE) {
        throw Error(Stage::Render,
                    std::string(what) + ": " +
                        (embree_last_error.empty() ? "Embree error " + std::to_string(int(e))
                                                   : embree_last_error));
    }
}

bool finite3(const Eigen::Vector3f& v) {
    return v.allFinite();
}

// Rejects models the renderer cannot trace, naming the array and index.
void validate_model(const SurfaceModel& m) {
    const std::size_t n = m.thick_count();
    auto fail = [](const std::string& msg) { throw Error(Stage::Render, "SurfaceModel: " + msg); };
    if (m.G.size() != n)
        fail("G has " + std::to_string(m.G.size()) + " entries, centre has " + std::to_string(n));
    if (m.coeff.size() != n)
        fail("coeff has " + std::to_string(m.coeff.size()) + " entries, centre has " +
             std::to_string(n));
    if (!m.bounds.empty() && m.bounds.size() != n)
        fail("bounds has " + std::to_string(m.bounds.size()) + " entries, centre has " +
             std::to_string(n));
    if (!m.attribute.empty() && m.attribute.size() != n)
        fail("attribute has " + std::to_string(m.attribute.size()) + " entries, centre has " +
             std::to_string(n));
    if (m.inner_radius.size() != m.inner_count())
        fail("inner_radius has " + std::to_string(m.inner_radius.size()) +
             " entries, inner_centre has " + std::to_string(m.inner_count()));
    if (!m.origin.allFinite()) fail("origin is not finite");
    if (n + m.inner_count() > 0 && !(m.h_avg > 0.0f && std::isfinite(m.h_avg)))
        fail("h_avg must be finite and > 0");
    if (!(m.iso > 0.0f && std::isfinite(m.iso))) fail("iso must be finite and > 0");
    for (std::size_t i = 0; i < n; ++i) {
        if (!finite3(m.centre[i])) fail("centre[" + std::to_string(i) + "] is not finite");
        if (!m.G[i].allFinite()) fail("G[" + std::to_string(i) + "] is not finite");
        if (!(std::abs(m.G[i].determinant()) > 0.0f))
            fail("G[" + std::to_string(i) + "] is singular");
        if (!std::isfinite(m.coeff[i]) || m.coeff[i] < 0.0f)
            fail("coeff[" + std::to_string(i) + "] is negative or not finite");
        if (!m.attribute.empty() && !std::isfinite(m.attribute[i]))
            fail("attribute[" + std::to_string(i) + "] is not finite");
    }
    for (std::size_t i = 0; i < m.inner_count(); ++i) {
        if (!finite3(m.inner_centre[i]))
            fail("inner_centre[" + std::to_string(i) + "] is not finite");
        if (!(m.inner_radius[i] > 0.0f && std::isfinite(m.inner_radius[i])))
            fail("inner_radius[" + std::to_string(i) + "] must be finite and > 0");
    }
}

} // namespace

AABB ellipsoid_bounds(const Eigen::Vector3f& c, const Eigen::Matrix3f& G) {
    const Eigen::Matrix3d Gi = G.cast<double>().inverse();
    AABB b;
    for (int k = 0; k < 3; ++k) {
        const double e = Gi.row(k).norm();
        // A relative pad keeps rounding in the box test from clipping grazing rays.
        const double pad = 1e-6 * e + 1e-7 * std::abs(double(c[k]));
        b.lo[k] = static_cast<float>(c[k] - e - pad);
        b.hi[k] = static_cast<float>(c[k] + e + pad);
    }
    return b;
}

std::shared_ptr<RTCDeviceTy> shared_device() {
    static std::mutex mutex;
    static std::weak_ptr<RTCDeviceTy> weak;
    std::lock_guard<std::mutex> lock(mutex);
    if (auto d = weak.lock()) return d;
    RTCDevice raw = rtcNewDevice(nullptr);
    if (!raw) throw Error(Stage::Render, "rtcNewDevice failed: " + embree_last_error);
    rtcSetDeviceErrorFunction(raw, embree_error, nullptr);
    std::shared_ptr<RTCDeviceTy> d(raw, [](RTCDevice p) { rtcReleaseDevice(p); });
    weak = d;
    return d;
}

} // namespace detail

namespace {

RTCScene user_scene(RTCDevice device, unsigned count, void* user, RTCBoundsFunction bounds,
                    RTCIntersectFunctionN intersect, RTCOccludedFunctionN occluded,
                    BuildQuality quality) {
    RTCScene scene = rtcNewScene(device);
    const RTCBuildQuality q = quality == BuildQuality::Low      ? RTC_BUILD_QUALITY_LOW
                              : quality == BuildQuality::Medium ? RTC_BUILD_QUALITY_MEDIUM
                                                                : RTC_BUILD_QUALITY_HIGH;
    rtcSetSceneBuildQuality(scene, q);
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_USER);
    rtcSetGeometryUserPrimitiveCount(g, count);
    rtcSetGeometryUserData(g, user);
    rtcSetGeometryBoundsFunction(g, bounds, user);
    rtcSetGeometryIntersectFunction(g, intersect);
    rtcSetGeometryOccludedFunction(g, occluded);
    rtcSetGeometryBuildQuality(g, q);
    rtcCommitGeometry(g);
    rtcAttachGeometry(scene, g);
    rtcReleaseGeometry(g);
    rtcCommitScene(scene);
    return scene;
}

// 30-bit Morton code of p within [lo, lo + extent].
uint32_t morton(const Eigen::Vector3f& p, const Eigen::Vector3f& lo, float inv_extent) {
    auto spread = [](uint32_t v) {
        v = (v | (v << 16)) & 0x030000FFu;
        v = (v | (v << 8)) & 0x0300F00Fu;
        v = (v | (v << 4)) & 0x030C30C3u;
        v = (v | (v << 2)) & 0x09249249u;
        return v;
    };
    uint32_t c[3];
    for (int a = 0; a < 3; ++a) {
        const float u = std::min(std::max((p[a] - lo[a]) * inv_extent, 0.0f), 1.0f);
        c[a] = static_cast<uint32_t>(u * 1023.0f);
    }
    return spread(c[0]) | (spread(c[1]) << 1) | (spread(c[2]) << 2);
}

// Permutation that sorts points along a Morton curve: kernels that a ray meets together
// then sit together in memory, which the callbacks' record loads are bound by.
std::vector<uint32_t> morton_order(const std::vector<Eigen::Vector3f>& pts) {
    AABB b;
    for (const auto& p : pts)
        b.extend(p);
    std::vector<uint32_t> order(pts.size());
    if (pts.empty()) return order;
    const float extent = (b.hi - b.lo).maxCoeff();
    const float inv = extent > 0 ? 1.0f / extent : 0.0f;
    std::vector<std::pair<uint32_t, uint32_t>> keyed(pts.size());
    for (std::size_t i = 0; i < pts.size(); ++i)
        keyed[i] = {morton(pts[i], b.lo, inv), static_cast<uint32_t>(i)};
    // Ties (points in one Morton cell) by position, not by index: the same kernels in another
    // order (a model gathered from MPI ranks) give the same scene, hence the same image.
    std::sort(keyed.begin(), keyed.end(), [&](const auto& a, const auto& b) {
        if (a.first != b.first) return a.first < b.first;
        const Eigen::Vector3f &p = pts[a.second], &q = pts[b.second];
        if (p.x() != q.x()) return p.x() < q.x();
        if (p.y() != q.y()) return p.y() < q.y();
        if (p.z() != q.z()) return p.z() < q.z();
        return a.second < b.second;
    });
    for (std::size_t i = 0; i < pts.size(); ++i)
        order[i] = keyed[i].second;
    return order;
}

} // namespace

Scene::Impl::Impl(const SurfaceModel& m, const std::vector<TriangleMesh>& meshes,
                  BuildQuality quality)
    : model(m) {
    detail::validate_model(model);
    switch (quality) {
    case BuildQuality::Low:
    case BuildQuality::Medium:
    case BuildQuality::High:
        break;
    default:
        throw Error(Stage::Render, "Scene: unknown build quality " +
                                       std::to_string(static_cast<int>(quality)));
    }
    const std::size_t n = model.thick_count();
    if (model.bounds.empty()) {
        model.bounds.resize(n);
        for (std::size_t i = 0; i < n; ++i)
            model.bounds[i] = detail::ellipsoid_bounds(model.centre[i], model.G[i]);
    }
    kernels.resize(n);
    kernel_bounds.resize(n);
    has_attribute = !model.attribute.empty() && n > 0;
    if (has_attribute) {
        attribute_min = attribute_max = model.attribute[0];
    }
    const std::vector<uint32_t> korder = morton_order(model.centre);
    for (std::size_t j = 0; j < n; ++j) {
        const std::size_t i = korder[j];
        kernel_bounds[j] = model.bounds[i];
        detail::KernelRecord& k = kernels[j];
        for (int a = 0; a < 3; ++a)
            k.c[a] = model.centre[i][a];
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c)
                k.G[3 * r + c] = model.G[i](r, c);
        k.coeff = model.coeff[i];
        k.attribute = has_attribute ? model.attribute[i] : 0.0f;
        k.pad[0] = k.pad[1] = 0.0f;
        if (has_attribute) {
            attribute_min = std::min(attribute_min, model.attribute[i]);
            attribute_max = std::max(attribute_max, model.attribute[i]);
        }
    }
    inner.resize(model.inner_count());
    const std::vector<uint32_t> sorder = morton_order(model.inner_centre);
    for (std::size_t j = 0; j < inner.size(); ++j) {
        const std::size_t i = sorder[j];
        for (int a = 0; a < 3; ++a)
            inner[j].c[a] = model.inner_centre[i][a];
        inner[j].r = model.inner_radius[i];
    }
    for (std::size_t g = 0; g < meshes.size(); ++g) {
        const TriangleMesh& mesh = meshes[g];
        if (mesh.indices.size() % 3 != 0)
            throw Error(Stage::Render, "TriangleMesh[" + std::to_string(g) + "]: indices count " +
                                           std::to_string(mesh.indices.size()) +
                                           " is not a multiple of 3");
        for (std::size_t i = 0; i < mesh.indices.size(); ++i)
            if (mesh.indices[i] >= mesh.vertices.size())
                throw Error(Stage::Render, "TriangleMesh[" + std::to_string(g) + "]: indices[" +
                                               std::to_string(i) + "] out of range");
        for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
            if (!mesh.vertices[i].allFinite())
                throw Error(Stage::Render, "TriangleMesh[" + std::to_string(g) + "]: vertices[" +
                                               std::to_string(i) + "] is not finite");
    }

    device = detail::shared_device();
    RTCDevice dev = device.get();
    if (n > 0)
        ellipsoids = user_scene(dev, static_cast<unsigned>(n), this, detail::ellipsoid_bounds_cb,
                                detail::ellipsoid_intersect_cb, detail::ellipsoid_occluded_cb,
                                quality);
    if (!inner.empty())
        spheres =
            user_scene(dev, static_cast<unsigned>(inner.size()), this, detail::sphere_bounds_cb,
                       detail::sphere_intersect_cb, detail::sphere_occluded_cb, quality);
    bool any_triangles = false;
    for (const auto& mesh : meshes)
        any_triangles |= !mesh.indices.empty();
    if (any_triangles) {
        triangles = rtcNewScene(dev);
        for (const auto& mesh : meshes) {
            if (mesh.indices.empty()) continue;
            RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
            float* v = static_cast<float*>(
                rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                        3 * sizeof(float), mesh.vertices.size()));
            for (std::size_t i = 0; i < mesh.vertices.size(); ++i) // world -> model coordinates
                for (int a = 0; a < 3; ++a)
                    v[3 * i + a] =
                        static_cast<float>(double(mesh.vertices[i][a]) - model.origin[a]);
            unsigned* idx = static_cast<unsigned*>(
                rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                        3 * sizeof(unsigned), mesh.indices.size() / 3));
            for (std::size_t i = 0; i < mesh.indices.size(); ++i)
                idx[i] = mesh.indices[i];
            rtcCommitGeometry(g);
            const unsigned id = rtcAttachGeometry(triangles, g);
            rtcReleaseGeometry(g);
            if (mesh_colour.size() <= id) mesh_colour.resize(id + 1, mesh.colour);
            mesh_colour[id] = mesh.colour;
        }
        rtcCommitScene(triangles);
    }
    try {
        detail::check_device(dev, "building the Embree scenes");
    } catch (...) {
        release(); // the destructor does not run when the constructor throws
        throw;
    }
}

Scene::Impl::~Impl() {
    release();
}

void Scene::Impl::release() {
    if (ellipsoids) rtcReleaseScene(ellipsoids);
    if (spheres) rtcReleaseScene(spheres);
    if (triangles) rtcReleaseScene(triangles);
    ellipsoids = spheres = triangles = nullptr;
}

Scene::Scene(const SurfaceModel& model, const std::vector<TriangleMesh>& meshes,
             BuildQuality quality)
    : impl_(std::make_unique<Impl>(model, meshes, quality)) {}
Scene::~Scene() = default;
const SurfaceModel& Scene::model() const {
    return impl_->model;
}

} // namespace fluidray
