// fluidray/render.hpp — direct ray tracing of a SurfaceModel with Embree (paper §4.3).
#pragma once
#include "fluidray/model.hpp"
#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace fluidray {

// What a frame shows; values match the C ABI's fluidray_mode.
enum class RenderMode : int {
    Opaque = 0,      // first surface hit, headlight shading
    Shadows = 1,     // opaque + hard shadows from one directional light
    AO = 2,          // opaque + hard shadows + ambient occlusion (16 cosine samples)
    Transparent = 3, // see-through, Beer–Lambert absorption, Fresnel-weighted reflection
};

// Lower-case name of a mode as the command lines and stats spell it ("opaque", "ao", ...).
const char* mode_name(RenderMode m) noexcept;

// Transfer functions for colour mapping; values match the C ABI's fluidray_colormap.
enum class Colormap : int { Viridis = 0, Coolwarm = 1, Greyscale = 2 };

// Pinhole camera in world coordinates. fov is the vertical field of view in degrees; one
// ray through each pixel centre; image row 0 at the top.
struct Camera {
    Eigen::Vector3d eye{0, 0, 5};
    Eigen::Vector3d target{0, 0, 0};
    Eigen::Vector3d up{0, 1, 0};
    double fov_deg = 45.0;

    // A camera that frames `bounds` (world coordinates) from a default oblique direction
    // (0.8, 0.55, 1) with y up: the nearest eye at which all eight corners fit, plus 5 %.
    static Camera frame(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double aspect,
                        double fov_deg = 45.0);
};

// Static triangle geometry (a floor, a tank, an obstacle) in world coordinates.
struct TriangleMesh {
    std::vector<Eigen::Vector3f> vertices;
    std::vector<uint32_t> indices; // 3 per triangle
    Eigen::Vector3f colour{0.7f, 0.7f, 0.7f};
};

// Knobs of the renderer; lengths in units of h_avg unless stated.
struct RenderConfig {
    int width = 1920;
    int height = 1080;
    RenderMode mode = RenderMode::Opaque;
    // Colour mapping of the model's attribute; off when the model has none.
    bool colour_map = false;
    Colormap colormap = Colormap::Viridis;
    float range_min = 0.0f, range_max = 1.0f; // value range of the transfer function
    bool auto_range = true;                   // range from the attribute's min/max
    // Intersection.
    double step = 0.1;               // uniform sampling step, units of h_avg
    int bisection_iterations = 8;    // value-weighted bisection steps
    double offset_culling = 0.5;     // offset culling distance, units of h_avg; <= 0 off
    bool interval_skipping = true;   // skip merged inner-sphere intervals
    bool occlusion_fast_path = true; // secondary rays: spheres first, no bisection
    bool reference = false; // all kernels, no culling, step 0.005, 40 bisections, double
    // Error-bounded mode: > 0 bounds the depth error against the reference (its 99th
    // percentile over the pixels both hit, units of h_avg); the renderer then picks the step,
    // bisection_iterations, offset_culling and precision that meet it at least cost (they
    // override the fields above; RenderStats::settings says which). The rule and its
    // measurements are in docs/RENDER.md. 0 = off.
    double tolerance = 0.0;
    // For live views (opaque, shadows, AO; ignored in transparent and reference mode): trace
    // the pixels with even x and y, and the others only where those neighbours disagree (a
    // hit/miss edge, another surface, depth spread > 0.5 h_avg, normals > 25 degrees apart, a
    // colour step > 8/255); elsewhere fill them with the neighbours' mean. Its error against
    // the reference is in docs/BENCHMARKS.md (render_floor).
    bool adaptive = false;
    // Shading.
    int ao_samples = 16;
    double ao_distance = 8.0;                       // AO ray length, units of h_avg
    Eigen::Vector3f light_dir{-0.4f, -1.0f, -0.3f}; // direction the light travels
    Eigen::Vector3f surface_colour{0.35f, 0.55f, 0.85f};
    Eigen::Vector3f background{1.0f, 1.0f, 1.0f};
    double absorption = 0.5; // transparent: Beer–Lambert coefficient, per h_avg
    int max_transparent_bounces = 8;
    uint64_t seed = 7;     // AO sample sequence
    int threads = 0;       // 0 = default
    int tile_size = 32;    // pixels
    bool progress = false; // progress bar on stderr (only when the render takes > 1 s)
    // Extra outputs.
    bool normals = false;       // fill Image::normal (world-space unit normals; 0 for misses)
    bool kernel_counts = false; // fill Image::kernel_count (kernels gathered per primary ray)
};

// An RGBA8 image with optional float depth (ray distance, +inf for misses) and normals.
struct Image {
    int width = 0, height = 0;
    std::vector<uint8_t> rgba;          // 4 * width * height, row 0 at the top
    std::vector<float> depth;           // width * height
    std::vector<float> normal;          // 3 * width * height (empty unless RenderConfig::normals)
    std::vector<uint16_t> kernel_count; // width * height, kernels gathered per primary ray
                                        // (saturating; empty unless RenderConfig::kernel_counts)
};

// The intersection settings a render used (RenderConfig's, or those its tolerance chose).
struct IntersectionSettings {
    double step = 0.1;           // units of h_avg
    int bisection_iterations = 8;
    double offset_culling = 0.5; // units of h_avg; <= 0 off
    bool precise = false;        // double precision
};

// Counters of one render.
struct RenderStats {
    IntersectionSettings settings;
    double render_s = 0.0;
    uint64_t rays = 0;             // primary rays
    uint64_t secondary_rays = 0;   // shadow, AO and transparent continuation rays
    uint64_t kernels_gathered = 0; // candidate kernels collected over primary rays
    uint64_t samples = 0;          // field evaluations over primary rays
    uint64_t full_pass_rays = 0;   // primary rays that needed the second (full) pass
    double kernels_per_ray_mean = 0.0;
    double samples_per_ray_mean = 0.0;
};

// The settings RenderConfig::tolerance picks: the cheapest whose estimated depth error (p99,
// units of h_avg) is within half the tolerance, for hits at most far_h h_avg from the eye.
IntersectionSettings settings_for_tolerance(double tolerance, double far_h);

// A rectangle of pixels [x0, x1) x [y0, y1).
struct PixelRegion {
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

// What a Scene's BVH build spends on quality (Embree's RTC_BUILD_QUALITY_*). High traces
// fastest; Low builds the ellipsoid and sphere BVHs about 2.7x faster and traces about 5 %
// slower (bench_render_floor): for a scene rendered only once or twice, such as each timestep
// of a simulation that is watched live.
enum class BuildQuality : int { Low = 0, Medium = 1, High = 2 };

// The Embree scenes built from one SurfaceModel: ellipsoid user geometry, inner spheres
// (only when there are inner particles) and optional triangles. Rebuilt only when the model
// changes; camera, mode and colour changes reuse it.
class Scene {
  public:
    explicit Scene(const SurfaceModel& model, const std::vector<TriangleMesh>& meshes = {},
                   BuildQuality quality = BuildQuality::High);
    ~Scene();
    Scene(const Scene&) = delete;
    Scene& operator=(const Scene&) = delete;
    const SurfaceModel& model() const;
    struct Impl;
    Impl& impl() const { return *impl_; }

  private:
    std::unique_ptr<Impl> impl_;
};

// Renders the whole image, or only `region` (other pixels are left as background).
Image render(const Scene& scene, const Camera& camera, const RenderConfig& config,
             RenderStats* stats = nullptr, const PixelRegion* region = nullptr);

// Renders only `region` of the config's image into an image of the region's size (pixel
// (x, y) at (x - x0, y - y0)), each pixel exactly as render() of the whole image traces it.
Image render_region(const Scene& scene, const Camera& camera, const RenderConfig& config,
                    const PixelRegion& region, RenderStats* stats = nullptr);

// Error of one depth image against another (usually the reference).
struct DepthError {
    double median = 0.0; // median |depth_a - depth_b| / h_avg over pixels both hit
    double p99 = 0.0;    // 99th percentile of the same
    double max = 0.0;
    double mismatch_fraction = 0.0; // fraction of pixels where exactly one image hits
    std::size_t both_hit = 0;
};
DepthError compare_depth(const Image& a, const Image& b, double h_avg);

} // namespace fluidray
