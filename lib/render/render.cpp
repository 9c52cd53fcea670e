// render/render.cpp — render(): validates the config, splits the image (or a PixelRegion) into
// tiles traced in parallel with OpenMP dynamic scheduling, and sums the statistics.
#include "fluidray/error.hpp"
#include "fluidray/names.hpp"
#include "render/camera.hpp"
#include "render/shade.hpp"
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <omp.h>
#include <unistd.h>

namespace fluidray {

const char* mode_name(RenderMode m) noexcept {
    return name_of(m); // the one table, include/fluidray/names.hpp
}

IntersectionSettings settings_for_tolerance(double tolerance, double far_h) {
    // Two errors add up (bench_render_error, bench_render_tolerance; docs/RENDER.md): the
    // bracket's interpolation, which each value-weighted bisection step shrinks, and float's
    // rounding of the ray parameter, a few units in the last place of the farthest hit. The
    // step stays 0.1 h_avg and culling 0.5 h_avg, the fastest there are (a coarser step
    // gathers more kernels per window and costs more); only the bisections and the precision
    // move. The cheapest candidate whose error estimate is within half the tolerance wins.
    struct Candidate {
        int bisection;
        bool precise;
        double interpolation; // p99 at step 0.1 h_avg, h_avg
    };
    static const Candidate kCandidates[] = {
        {0, false, 1.6e-2}, {2, false, 1.7e-3}, {4, false, 1e-5},
        {4, true, 1e-5},    {8, true, 1e-9},
    };
    const double rounding_float = 8.0 * std::ldexp(1.0, -24) * far_h;
    IntersectionSettings s;
    s.step = 0.1;
    s.offset_culling = 0.5;
    for (const Candidate& c : kCandidates) {
        s.bisection_iterations = c.bisection;
        s.precise = c.precise;
        if (c.interpolation + (c.precise ? 0.0 : rounding_float) <= 0.5 * tolerance) break;
    }
    return s; // below every estimate: the most precise candidate
}

namespace {

void validate_config(const RenderConfig& c) {
    auto fail = [](const std::string& m) { throw Error(Stage::Render, "RenderConfig: " + m); };
    if (c.width <= 0 || c.height <= 0 || c.width > 65536 || c.height > 65536)
        fail("width and height must be in [1, 65536], got " + std::to_string(c.width) + "x" +
             std::to_string(c.height));
    if (!(c.step > 0.0) || !std::isfinite(c.step)) fail("step must be finite and > 0");
    if (c.bisection_iterations < 0 || c.bisection_iterations > 200)
        fail("bisection_iterations must be in [0, 200]");
    if (!std::isfinite(c.offset_culling)) fail("offset_culling must be finite");
    if (!(c.tolerance >= 0.0) || !std::isfinite(c.tolerance))
        fail("tolerance must be finite and >= 0 (0 = off)");
    if (c.ao_samples < 0 || c.ao_samples > 4096) fail("ao_samples must be in [0, 4096]");
    if (!(c.ao_distance > 0.0) || !std::isfinite(c.ao_distance))
        fail("ao_distance must be finite and > 0");
    if (!c.light_dir.allFinite() || !(c.light_dir.norm() > 0.0f))
        fail("light_dir must be finite and non-zero");
    if (!(c.absorption >= 0.0) || !std::isfinite(c.absorption))
        fail("absorption must be finite and >= 0");
    if (c.max_transparent_bounces < 0 || c.max_transparent_bounces > 1000)
        fail("max_transparent_bounces must be in [0, 1000]");
    if (c.threads < 0) fail("threads must be >= 0");
    if (c.tile_size <= 0) fail("tile_size must be > 0");
    if (!c.surface_colour.allFinite() || !c.background.allFinite()) fail("colours must be finite");
    if (!std::isfinite(c.range_min) || !std::isfinite(c.range_max)) fail("range must be finite");
    switch (c.mode) {
    case RenderMode::Opaque:
    case RenderMode::Shadows:
    case RenderMode::AO:
    case RenderMode::Transparent:
        break;
    default:
        fail("unknown mode " + std::to_string(static_cast<int>(c.mode)));
    }
    switch (c.colormap) {
    case Colormap::Viridis:
    case Colormap::Coolwarm:
    case Colormap::Greyscale:
        break;
    default:
        fail("unknown colormap " + std::to_string(static_cast<int>(c.colormap)));
    }
}

uint8_t to_byte(float v) {
    if (!(v > 0.0f)) return 0;
    if (v >= 1.0f) return 255;
    return static_cast<uint8_t>(std::lround(v * 255.0f));
}

// A progress bar on stderr, drawn only once the render has run for a second.
class Progress {
  public:
    // Off when stderr is not a terminal: a log file should not fill with carriage returns.
    Progress(bool on, std::size_t total)
        : on_(on && isatty(STDERR_FILENO)), total_(total), t0_(clock::now()) {}
    void tick() {
        const std::size_t done = ++done_;
        if (!on_ || omp_get_thread_num() != 0) return;
        const double s = std::chrono::duration<double>(clock::now() - t0_).count();
        if (s < 1.0) return;
        const int percent = int(100 * done / std::max<std::size_t>(1, total_));
        if (percent == last_percent_) return; // redraw only when the figure changes
        last_percent_ = percent;
        const int width = 40, filled = int(width * done / std::max<std::size_t>(1, total_));
        std::fprintf(stderr, "\rrender [%.*s%*s] %3d%% %.1fs", filled,
                     "########################################", width - filled, "",
                     int(100 * done / std::max<std::size_t>(1, total_)), s);
        drawn_ = true;
    }
    ~Progress() {
        if (drawn_) std::fprintf(stderr, "\n");
    }

  private:
    using clock = std::chrono::steady_clock;
    bool on_;
    std::size_t total_;
    std::atomic<std::size_t> done_{0};
    clock::time_point t0_;
    bool drawn_ = false;
    int last_percent_ = -1;
};

// Adaptive sampling: pixel `out` is the mean of its traced neighbours n[0, k) when they all
// exist and agree (all missed, or all met the same surface within 0.5 h_avg of depth, normals
// within 25 degrees, colours within 8/255); false when the pixel must be traced.
bool fill_from(const detail::PixelResult* const* n, int k, double h_avg, detail::PixelResult& out) {
    for (int i = 0; i < k; ++i)
        if (!n[i] || n[i]->surface != n[0]->surface) return false;
    out = detail::PixelResult();
    out.surface = n[0]->surface;
    if (n[0]->surface < 0) {
        out.colour = n[0]->colour;
        out.depth = n[0]->depth;
        for (int i = 1; i < k; ++i)
            if ((n[i]->colour - out.colour).cwiseAbs().maxCoeff() > 8.0f / 255.0f) return false;
        return true;
    }
    float dlo = n[0]->depth, dhi = n[0]->depth;
    Eigen::Vector3f colour = Eigen::Vector3f::Zero(), normal = Eigen::Vector3f::Zero();
    double depth = 0.0;
    for (int i = 0; i < k; ++i) {
        dlo = std::min(dlo, n[i]->depth);
        dhi = std::max(dhi, n[i]->depth);
        for (int j = 0; j < i; ++j) {
            if (n[i]->normal.dot(n[j]->normal) < 0.906f) return false; // cos 25 degrees
            if ((n[i]->colour - n[j]->colour).cwiseAbs().maxCoeff() > 8.0f / 255.0f) return false;
        }
        colour += n[i]->colour;
        normal += n[i]->normal;
        depth += n[i]->depth;
    }
    if (double(dhi) - double(dlo) > 0.5 * h_avg) return false;
    out.colour = colour / float(k);
    out.normal = normal.normalized();
    out.depth = float(depth / k);
    return true;
}

} // namespace

namespace {

// render() and render_region(): with `crop`, the image holds only the region (pixel (x, y) of
// the full image at (x - x0, y - y0)); every pixel is traced exactly as in the full image (the
// per-pixel sample seeds use the full image's index), so bands stitch to it bit for bit.
Image render_pixels(const Scene& scene, const Camera& camera, const RenderConfig& config,
                    RenderStats* stats, const PixelRegion* region, bool crop) {
    const auto t_start = std::chrono::steady_clock::now();
    validate_config(config);
    const Scene::Impl& S = scene.impl();
    const SurfaceModel& M = S.model;
    const int W = config.width, H = config.height;
    PixelRegion R{0, 0, W, H};
    if (region) {
        R = *region;
        if (R.x0 < 0 || R.y0 < 0 || R.x1 > W || R.y1 > H || R.x0 > R.x1 || R.y0 > R.y1)
            throw Error(Stage::Render, "PixelRegion [" + std::to_string(R.x0) + "," +
                                           std::to_string(R.x1) + ")x[" + std::to_string(R.y0) +
                                           "," + std::to_string(R.y1) + ") outside the " +
                                           std::to_string(W) + "x" + std::to_string(H) + " image");
    }
    const detail::PinholeRays rays(camera, W, H);

    // Knobs in model units; reference mode overrides the accuracy ones.
    const double h = M.h_avg > 0.0f ? double(M.h_avg) : 1.0;
    detail::IntersectParams ip;
    ip.iso = M.iso;
    ip.step = config.step * h;
    ip.offset = config.offset_culling * h;
    ip.bisection = config.bisection_iterations;
    ip.interval_skipping = config.interval_skipping;
    ip.precise = false;
    if (config.reference) { // the accuracy knobs only: inner intervals define the surface
        ip.step = 0.005 * h;
        ip.offset = 0.0;
        ip.bisection = 40;
        ip.precise = true;
    } else if (config.tolerance > 0.0) {
        // The farthest a hit can lie from the eye: float's rounding grows with it.
        const AABB b = M.bounds_all();
        double far = 0.0;
        for (int c = 0; c < 8; ++c) {
            const Eigen::Vector3d corner(c & 1 ? b.hi.x() : b.lo.x(), c & 2 ? b.hi.y() : b.lo.y(),
                                         c & 4 ? b.hi.z() : b.lo.z());
            far = std::max(far, (corner - (camera.eye - M.origin)).norm());
        }
        const IntersectionSettings t = settings_for_tolerance(config.tolerance, far / h);
        ip.step = t.step * h;
        ip.offset = t.offset_culling * h;
        ip.bisection = t.bisection_iterations;
        ip.precise = t.precise;
    }
    detail::ShadeParams sp;
    sp.mode = config.mode;
    sp.colour_map = config.colour_map && S.has_attribute;
    sp.colormap = config.colormap;
    sp.range_lo = config.auto_range ? S.attribute_min : config.range_min;
    sp.range_hi = config.auto_range ? S.attribute_max : config.range_max;
    sp.to_light = -config.light_dir.cast<double>().normalized();
    sp.sky_up = rays.up;
    sp.surface_colour = config.surface_colour;
    sp.background = config.background;
    sp.h = h;
    sp.ray_offset = 0.1 * h;
    sp.ao_distance = config.ao_distance * h;
    sp.ao_samples = config.ao_samples;
    sp.absorption = config.absorption / h;
    sp.max_bounces = config.max_transparent_bounces;
    sp.fast_occlusion = config.occlusion_fast_path && !config.reference;
    sp.seed = config.seed;

    const bool adaptive = config.adaptive && !config.reference;
    Image img;
    const int ox = crop ? R.x0 : 0, oy = crop ? R.y0 : 0; // full-image origin of the output
    img.width = crop ? R.x1 - R.x0 : W;
    img.height = crop ? R.y1 - R.y0 : H;
    const std::size_t npix = std::size_t(img.width) * std::size_t(img.height);
    img.rgba.resize(4 * npix);
    for (std::size_t i = 0; i < npix; ++i) {
        img.rgba[4 * i + 0] = to_byte(config.background.x());
        img.rgba[4 * i + 1] = to_byte(config.background.y());
        img.rgba[4 * i + 2] = to_byte(config.background.z());
        img.rgba[4 * i + 3] = 255;
    }
    img.depth.assign(npix, std::numeric_limits<float>::infinity());
    if (config.normals) img.normal.assign(3 * npix, 0.0f);
    if (config.kernel_counts) img.kernel_count.assign(npix, 0);

    const int ts = config.tile_size;
    const int tiles_x = (R.x1 - R.x0 + ts - 1) / ts, tiles_y = (R.y1 - R.y0 + ts - 1) / ts;
    const int ntiles = tiles_x * tiles_y;
    const Eigen::Vector3d org = camera.eye - M.origin; // model coordinates
    Progress progress(config.progress, std::size_t(ntiles));

    uint64_t rays_n = 0, kernels = 0, samples = 0, full = 0, secondary = 0;
    const int threads = config.threads > 0 ? config.threads : omp_get_max_threads();
#pragma omp parallel num_threads(threads) reduction(+ : rays_n, kernels, samples, full, secondary)
    {
        detail::Tracer tracer(S, ip);
        detail::PixelCounters pc;
        std::vector<detail::Crossing> crossings;
        crossings.reserve(64);
        // Pixels (xs[l], ys[l]), l < count <= kPacket, as one packet of primary rays;
        // out(l, result) receives each.
        auto trace_packet = [&](const int* xs, const int* ys, int count, auto&& out) {
            constexpr int P = detail::kPacket;
            Eigen::Vector3d dir[P];
            bool valid[P];
            double tfar[P];
            detail::TriangleHit tri[P];
            detail::SurfaceHit hit[P];
            detail::QueryCounters qc[P];
            for (int l = 0; l < P; ++l) {
                valid[l] = l < count;
                dir[l] = rays.direction(xs[valid[l] ? l : 0], ys[valid[l] ? l : 0]);
                tri[l] = valid[l] ? detail::primary_triangle(tracer, org, dir[l])
                                  : detail::TriangleHit();
                tfar[l] = tri[l].t;
            }
            Eigen::Vector3d orgs[P];
            uint64_t pixel[P];
            for (int l = 0; l < P; ++l) {
                orgs[l] = org;
                pixel[l] = valid[l] ? uint64_t(ys[l]) * uint64_t(W) + uint64_t(xs[l]) : 0;
            }
            tracer.first_hits(orgs, dir, valid, tfar, true, sp.colour_map, hit, qc);
            detail::PixelResult res[P];
            detail::shade_surfaces(sp, tracer, S, count, org, dir, pixel, tri, hit, pc, res);
            for (int l = 0; l < count; ++l) {
                detail::PixelResult& r = res[l];
                r.kernels = qc[l].kernels;
                pc.primary.kernels += qc[l].kernels;
                pc.primary.samples += qc[l].samples;
                pc.primary.full_passes += qc[l].full_passes;
                pc.full_pass_rays += qc[l].full_passes > 0 ? 1 : 0;
                ++rays_n;
                out(l, r);
            }
        };
        // Adaptive sampling's traced pixels of a tile: the even-x, even-y ones from one column
        // and row before the tile to one after (its odd pixels' neighbours), and the pixels
        // filled from them cannot be.
        std::vector<detail::PixelResult> coarse;
        std::vector<int> pending_x, pending_y;
#pragma omp for schedule(dynamic, 1)
        for (int tile = 0; tile < ntiles; ++tile) {
            const int x0 = R.x0 + (tile % tiles_x) * ts, y0 = R.y0 + (tile / tiles_x) * ts;
            const int x1 = std::min(x0 + ts, R.x1), y1 = std::min(y0 + ts, R.y1);
            auto store = [&](int x, int y, const detail::PixelResult& r) {
                const std::size_t i = std::size_t(y - oy) * img.width + (x - ox);
                img.rgba[4 * i + 0] = to_byte(r.colour.x());
                img.rgba[4 * i + 1] = to_byte(r.colour.y());
                img.rgba[4 * i + 2] = to_byte(r.colour.z());
                img.depth[i] = r.depth;
                if (config.normals)
                    for (int a = 0; a < 3; ++a)
                        img.normal[3 * i + a] = r.normal[a];
                if (config.kernel_counts)
                    img.kernel_count[i] = uint16_t(std::min<uint64_t>(r.kernels, 65535));
            };
            // Primary rays of the pixels {x0, x0 + step, ...} x {y0, y0 + step, ...} below
            // (x1, y1), in packets of 4x2 of them (coherent: they share traversal and loads).
            auto trace_grid = [&](int gx0, int gy0, int gx1, int gy1, int step, auto&& out) {
                for (int by = gy0; by < gy1; by += 2 * step)
                    for (int bx = gx0; bx < gx1; bx += 4 * step) {
                        int xs[detail::kPacket], ys[detail::kPacket], n = 0;
                        for (int y = by; y < std::min(by + 2 * step, gy1); y += step)
                            for (int x = bx; x < std::min(bx + 4 * step, gx1); x += step) {
                                xs[n] = x;
                                ys[n++] = y;
                            }
                        trace_packet(xs, ys, n, [&](int l, const detail::PixelResult& r) {
                            out(xs[l], ys[l], r);
                        });
                    }
            };
            if (config.mode == RenderMode::Transparent) {
                for (int y = y0; y < y1; ++y)
                    for (int x = x0; x < x1; ++x) {
                        const std::size_t p = std::size_t(y) * W + x; // seeds its samples
                        store(x, y, detail::shade_pixel(sp, tracer, S, org, rays.direction(x, y),
                                                        p, crossings, pc));
                        ++rays_n;
                    }
            } else if (!adaptive) {
                trace_grid(x0, y0, x1, y1, 1, store);
            } else {
                // The even pixels from cx0 to cx1, cy0 to cy1 (inclusive, inside the image).
                const int cx0 = x0 & ~1, cy0 = y0 & ~1;
                const int cx1 = std::min(W - 1, x1) & ~1, cy1 = std::min(H - 1, y1) & ~1;
                const int ncx = (cx1 - cx0) / 2 + 1, ncy = (cy1 - cy0) / 2 + 1;
                coarse.assign(std::size_t(ncx) * std::size_t(ncy), detail::PixelResult());
                trace_grid(cx0, cy0, cx1 + 1, cy1 + 1, 2, [&](int x, int y, const detail::PixelResult& r) {
                    coarse[std::size_t((y - cy0) / 2) * ncx + (x - cx0) / 2] = r;
                });
                auto at = [&](int x, int y) -> const detail::PixelResult* {
                    if (x < cx0 || x > cx1 || y < cy0 || y > cy1) return nullptr;
                    return &coarse[std::size_t((y - cy0) / 2) * ncx + (x - cx0) / 2];
                };
                pending_x.clear();
                pending_y.clear();
                for (int y = y0; y < y1; ++y)
                    for (int x = x0; x < x1; ++x) {
                        const detail::PixelResult* n[4];
                        int k = 0;
                        if (x % 2 == 0 && y % 2 == 0) {
                            store(x, y, *at(x, y));
                            continue;
                        }
                        for (int dy = -(y % 2); dy <= y % 2; dy += 2)
                            for (int dx = -(x % 2); dx <= x % 2; dx += 2)
                                n[k++] = at(x + dx, y + dy);
                        detail::PixelResult filled;
                        if (fill_from(n, k, h, filled)) {
                            store(x, y, filled);
                        } else {
                            pending_x.push_back(x);
                            pending_y.push_back(y);
                        }
                    }
                for (std::size_t i = 0; i < pending_x.size(); i += detail::kPacket) {
                    const int n = int(std::min<std::size_t>(detail::kPacket, pending_x.size() - i));
                    trace_packet(&pending_x[i], &pending_y[i], n, [&](int l, const detail::PixelResult& r) {
                        store(pending_x[i + l], pending_y[i + l], r);
                    });
                }
            }
            progress.tick();
        }
        kernels += pc.primary.kernels;
        samples += pc.primary.samples;
        full += pc.full_pass_rays;
        secondary += pc.secondary_rays;
    }
    if (stats) {
        stats->settings = {ip.step / h, ip.bisection, ip.offset / h, ip.precise};
        stats->render_s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
        stats->rays = rays_n;
        stats->secondary_rays = secondary;
        stats->kernels_gathered = kernels;
        stats->samples = samples;
        stats->full_pass_rays = full;
        stats->kernels_per_ray_mean = rays_n ? double(kernels) / double(rays_n) : 0.0;
        stats->samples_per_ray_mean = rays_n ? double(samples) / double(rays_n) : 0.0;
    }
    return img;
}

} // namespace

Image render(const Scene& scene, const Camera& camera, const RenderConfig& config,
             RenderStats* stats, const PixelRegion* region) {
    return render_pixels(scene, camera, config, stats, region, false);
}

Image render_region(const Scene& scene, const Camera& camera, const RenderConfig& config,
                    const PixelRegion& region, RenderStats* stats) {
    return render_pixels(scene, camera, config, stats, &region, true);
}

} // namespace fluidray
