// test_render_optimisations.cpp — each optimisation against the plain path it replaces, on
// seeded random scenes (clusters of random ellipsoids with inner spheres): offset culling,
// interval skipping, the occlusion fast path; and default vs reference accuracy.
#include "fluidray/error.hpp"
#include "fluidray/generate.hpp"
#include "fluidray/preprocess.hpp"
#include "fluidray/render.hpp"
#include "render/intersect.hpp"
#include "render/scene.hpp"
#include "test_render_models.hpp"
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>

using namespace fluidray;
using namespace fluidray_test;

namespace {

struct MaskDiff {
    int only_one = 0;    // pixels where exactly one image hits
    double max_err = 0;  // max |depth difference| over pixels both hit, in h
    int colour_diff = 0; // pixels whose colour differs by more than 8/255 in a channel
};

MaskDiff diff(const Image& a, const Image& b, double h) {
    MaskDiff d;
    for (std::size_t i = 0; i < a.depth.size(); ++i) {
        const bool ha = std::isfinite(a.depth[i]), hb = std::isfinite(b.depth[i]);
        if (ha != hb)
            ++d.only_one;
        else if (ha)
            d.max_err = std::max(d.max_err, std::abs(double(a.depth[i]) - b.depth[i]) / h);
        for (int c = 0; c < 3; ++c)
            if (std::abs(int(a.rgba[4 * i + c]) - int(b.rgba[4 * i + c])) > 8) {
                ++d.colour_diff;
                break;
            }
    }
    return d;
}

RenderConfig small_config(RenderMode mode = RenderMode::Opaque) {
    RenderConfig cfg;
    cfg.width = 96;
    cfg.height = 72;
    cfg.mode = mode;
    return cfg;
}

// The splash scene: a lattice pool, a column of stretched ellipsoids (a sheet rising from it)
// and isolated droplets (k_n = 0.35 spheres) above, with brute-force densities.
SurfaceModel splash_scene(uint32_t seed) {
    const float h = 0.1f;
    SurfaceModel m;
    m.h_avg = h;
    add_lattice_block(m, Vector3f(0, 0, 0), 18, 6, 18, h, 0.7f);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (int i = 0; i < 40; ++i) { // sheet: flattened kernels along a curved band
        const float s = float(i) / 40.0f;
        const Vector3f p(0.3f + 0.6f * s, 0.3f + 0.35f * std::sin(3.0f * s),
                         0.35f + 0.05f * u(rng));
        const Matrix3f R = random_rotation(rng);
        const Matrix3f G =
            R * Vector3f(1 / 1.8f, 1 / 1.8f, 1 / 0.6f).asDiagonal() * R.transpose() / h;
        add_kernel(m, p, G, 1.0f, p.y());
    }
    for (int i = 0; i < 30; ++i) { // droplets
        const Vector3f r = draws<Vector3f>(u, rng);
        const Vector3f p(0.72f * r.x(), 0.5f + 0.4f * r.y(), 0.72f * r.z());
        add_kernel(m, p, Matrix3f::Identity() / (0.35f * h), 1.0f, p.y());
    }
    brute_force_coefficients(m);
    return m;
}

// The same view from `factor` times the distance.
Camera closer(Camera c, double factor) {
    c.eye = c.target + factor * (c.eye - c.target);
    return c;
}

// Lattice kernels with support 0.7 h: with support h the iso surface of a flat face lies
// ~0.48 h behind the first kernel entry, at the edge of the 0.5 h culling offset, and oblique
// rays would mostly fall through to the full pass.
SurfaceModel lattice_scene() {
    SurfaceModel m;
    m.h_avg = 0.1f;
    add_lattice_block(m, Vector3f(0, 0, 0), 14, 10, 12, 0.1f, 0.7f);
    brute_force_coefficients(m);
    return m;
}

} // namespace

TEST_CASE("offset culling gives the image of the plain all-hit path", "[render][optim]") {
    for (uint32_t seed : {11u, 12u, 13u}) {
        const SurfaceModel m = random_clusters(seed, 4, 40, 0.2f);
        Scene scene(m);
        const Camera cam = frame_model(m, 96.0 / 72.0);
        RenderConfig on = small_config(), off = small_config();
        off.offset_culling = 0.0;
        RenderStats s_on, s_off;
        const Image a = render(scene, cam, on, &s_on), b = render(scene, cam, off, &s_off);
        const MaskDiff d = diff(a, b, m.h_avg);
        INFO("seed " << seed << " only-one " << d.only_one << " max depth err/h " << d.max_err
                     << " kernels/ray on " << s_on.kernels_per_ray_mean << " off "
                     << s_off.kernels_per_ray_mean);
        CHECK(d.only_one == 0);     // measured 0 for every seed
        CHECK(d.max_err <= 2.5e-5); // measured 2.4e-6 h (float rounding of the depth)
    }
    // Through a block, culling must cut the kernels a ray collects (paper Fig. 4).
    const SurfaceModel m = lattice_scene();
    Scene scene(m);
    const Camera cam = closer(frame_model(m, 4.0 / 3.0), 0.7);
    RenderConfig on = small_config(), off = small_config();
    off.offset_culling = 0.0;
    RenderStats s_on, s_off;
    const Image a = render(scene, cam, on, &s_on), b = render(scene, cam, off, &s_off);
    const MaskDiff d = diff(a, b, m.h_avg);
    INFO("lattice: only-one " << d.only_one << " max err/h " << d.max_err << " kernels/ray on "
                              << s_on.kernels_per_ray_mean << " off "
                              << s_off.kernels_per_ray_mean);
    CHECK(d.only_one == 0);   // measured 0
    CHECK(d.max_err <= 5e-5); // measured 4.8e-6 h
    CHECK(s_on.kernels_per_ray_mean < 0.8 * s_off.kernels_per_ray_mean); // measured 0.67
}

TEST_CASE("culled windows through sub-iso spray give the image of the plain path",
          "[render][optim]") {
    // A lattice block behind a jittered grid of isolated kernels whose peak (coefficient
    // 0.15) stays below iso 0.2 and whose supports do not touch: a ray crosses up to
    // several of them before the block, each a culled window without a crossing.
    const float h = 0.1f;
    SurfaceModel m = lattice_scene();
    std::mt19937 rng(61);
    std::uniform_real_distribution<float> u(-0.1f, 0.1f);
    for (int k = 0; k < 5; ++k)
        for (int j = 0; j < 4; ++j)
            for (int i = 0; i < 5; ++i) {
                const Vector3f cell = Vector3f(float(i), float(j), float(k)) +
                                      draws<Vector3f>(u, rng);
                const Vector3f p = Vector3f(0.0f, 0.5f, 0.0f) + 2.2f * h * cell;
                add_kernel(m, p, Matrix3f::Identity() / h, 0.15f, p.y());
            }
    compute_bounds(m);
    Scene scene(m);
    const Camera cam = frame_model(m, 4.0 / 3.0);
    RenderConfig on = small_config(), off = small_config();
    off.offset_culling = 0.0;
    RenderStats s_on, s_off;
    const Image a = render(scene, cam, on, &s_on), b = render(scene, cam, off, &s_off);
    const MaskDiff d = diff(a, b, m.h_avg);
    INFO("only-one " << d.only_one << " max err/h " << d.max_err << " kernels/ray on "
                     << s_on.kernels_per_ray_mean << " off " << s_off.kernels_per_ray_mean
                     << " full-pass rays " << s_on.full_pass_rays);
    CHECK(d.only_one == 0);   // measured 0
    CHECK(d.max_err <= 5e-5); // measured 2.4e-6 h
    // Measured 0 (one window and then the full pass: 1482 of the 6912 rays), 2.16 kernels per
    // ray against the plain path's 2.54 (one window then the full pass: 2.72).
    CHECK(s_on.full_pass_rays == 0);
    CHECK(s_on.kernels_per_ray_mean < s_off.kernels_per_ray_mean);
}

TEST_CASE("interval skipping gives the image and the crossings of the plain path",
          "[render][optim]") {
    for (uint32_t seed : {21u, 22u, 23u}) {
        const SurfaceModel m = random_clusters(seed, 4, 40, 0.2f);
        REQUIRE(m.inner_count() > 5);
        Scene scene(m);
        const Camera cam = frame_model(m, 96.0 / 72.0);
        for (RenderMode mode : {RenderMode::Opaque, RenderMode::Transparent}) {
            RenderConfig on = small_config(mode), off = small_config(mode);
            off.interval_skipping = false;
            const Image a = render(scene, cam, on), b = render(scene, cam, off);
            const MaskDiff d = diff(a, b, m.h_avg);
            INFO("seed " << seed << " mode " << int(mode) << " only-one " << d.only_one
                         << " max depth err/h " << d.max_err << " colour diffs " << d.colour_diff);
            CHECK(d.only_one == 0);   // measured 0
            CHECK(d.max_err <= 1e-6); // measured 0: the same first hit
            // Measured 0 opaque, <= 1 transparent (a colour off by 9/255 at a re-entry).
            CHECK(d.colour_diff <= (mode == RenderMode::Opaque ? 0 : 5));
        }
        // Exits and re-entries along rays through the clusters, one by one.
        detail::IntersectParams ps;
        ps.step = 0.1 * m.h_avg;
        ps.offset = 0;
        ps.iso = m.iso;
        detail::IntersectParams pp = ps;
        pp.interval_skipping = false;
        detail::Tracer ts(scene.impl(), ps), tp(scene.impl(), pp);
        std::mt19937 rng(seed);
        std::uniform_real_distribution<double> u(-1.0, 1.0);
        int compared = 0, differing = 0;
        double max_dt = 0.0; // over the crossings that agree
        for (int r = 0; r < 300; ++r) {
            const std::size_t k = std::size_t(r) % m.inner_count();
            const Vector3d target = m.inner_centre[k].cast<double>();
            const Vector3d dir = draws<Vector3d>(u, rng).normalized();
            const Vector3d org = target - 10.0 * m.h_avg * dir;
            std::vector<detail::Crossing> cs, cp;
            detail::QueryCounters q;
            ts.crossings(org, dir, 0, 1e30, 64, false, cs, q);
            tp.crossings(org, dir, 0, 1e30, 64, false, cp, q);
            if (cs.size() != cp.size()) {
                ++differing;
                continue;
            }
            for (std::size_t i = 0; i < cs.size(); ++i) {
                ++compared;
                if (cs[i].entering != cp[i].entering ||
                    std::abs(cs[i].t - cp[i].t) > 2.5e-5 * m.h_avg) // measured 2.4e-6 h
                    ++differing;
                else
                    max_dt = std::max(max_dt, std::abs(cs[i].t - cp[i].t) / m.h_avg);
            }
        }
        INFO("seed " << seed << " crossings compared " << compared << " differing " << differing
                     << " max |dt|/h of the others " << max_dt);
        CHECK(compared > 600); // measured 740-772
        // Measured 0-2: an exit-and-re-entry inside one sampling step is seen by only one.
        CHECK(differing <= 3);
    }
}

TEST_CASE("the occlusion fast path gives the shadows and AO of the full intersection",
          "[render][optim]") {
    for (uint32_t seed : {31u, 32u}) {
        const SurfaceModel m = random_clusters(seed, 4, 40, 0.2f);
        Scene scene(m);
        const Camera cam = frame_model(m, 96.0 / 72.0);
        for (RenderMode mode : {RenderMode::Shadows, RenderMode::AO}) {
            RenderConfig fast = small_config(mode), full = small_config(mode);
            full.occlusion_fast_path = false;
            if (mode == RenderMode::AO) {
                fast.width = full.width = 48;
                fast.height = full.height = 36;
            }
            const Image a = render(scene, cam, fast), b = render(scene, cam, full);
            const MaskDiff d = diff(a, b, m.h_avg);
            INFO("seed " << seed << " mode " << int(mode) << " only-one " << d.only_one
                         << " colour diffs " << d.colour_diff);
            CHECK(d.only_one == 0);
            CHECK(d.max_err == 0.0);
            CHECK(d.colour_diff == 0); // measured 0 for every seed and mode
        }
    }
}

TEST_CASE("the same image for any thread count", "[render]") {
    const uint32_t seed = 41;
    INFO("seed " << seed);
    const SurfaceModel m = random_clusters(seed, 3, 30, 0.2f);
    Scene scene(m);
    const Camera cam = frame_model(m, 96.0 / 72.0);
    RenderConfig c1 = small_config(RenderMode::AO), c2 = c1;
    c1.width = c2.width = 40;
    c1.height = c2.height = 30;
    c1.threads = 1;
    c2.threads = 2;
    c2.tile_size = 7;
    const Image a = render(scene, cam, c1), b = render(scene, cam, c2);
    CHECK(a.rgba == b.rgba);
    CHECK(std::memcmp(a.depth.data(), b.depth.data(), a.depth.size() * sizeof(float)) == 0);
}

TEST_CASE("default settings against the reference: lattice block and splash",
          "[render][accuracy]") {
    for (int scene_id = 0; scene_id < 2; ++scene_id) {
        const uint32_t seed = 5; // of the splash scene
        INFO("scene " << scene_id << (scene_id == 1 ? " seed 5" : ""));
        const SurfaceModel m = scene_id == 0 ? lattice_scene() : splash_scene(seed);
        Scene scene(m);
        const Camera cam = closer(frame_model(m, 4.0 / 3.0), 0.7);
        RenderConfig def;
        def.width = 80;
        def.height = 60;
        RenderConfig ref = def;
        ref.reference = true;
        const Image a = render(scene, cam, def), b = render(scene, cam, ref);
        const DepthError e = depth_error(a, b, m.h_avg);
        INFO("scene " << scene_id << " median " << e.median << " p99 " << e.p99 << " max " << e.max
                      << " mismatch " << e.mismatch_fraction << " both " << e.both_hit);
        // Measured (h): lattice median 6.0e-7, p99 2.4e-6, mismatch 0 of 4800 pixels; splash
        // median 1.2e-6, p99 3.6e-6, mismatch 2 pixels (grazing droplet edges).
        const bool lattice = scene_id == 0;
        CHECK(e.both_hit > (lattice ? 2400u : 1150u)); // measured 2671, 1286
        CHECK(e.median <= (lattice ? 6e-6 : 1.2e-5));
        CHECK(e.p99 <= (lattice ? 2.5e-5 : 3.6e-5));
        CHECK(e.mismatch_fraction * 4800.0 <= (lattice ? 0.0 : 20.0));
    }
}

TEST_CASE("region renders only its pixels, identical to the full image there", "[render]") {
    const uint32_t seed = 51;
    INFO("seed " << seed);
    const SurfaceModel m = random_clusters(seed, 3, 30, 0.2f);
    Scene scene(m);
    const Camera cam = frame_model(m, 96.0 / 72.0);
    const RenderConfig cfg = small_config();
    const Image full = render(scene, cam, cfg);
    const PixelRegion r{10, 20, 70, 50};
    const Image part = render(scene, cam, cfg, nullptr, &r);
    int inside_diff = 0, outside_hit = 0;
    for (int y = 0; y < cfg.height; ++y)
        for (int x = 0; x < cfg.width; ++x) {
            const std::size_t i = std::size_t(y) * cfg.width + x;
            const bool in = x >= r.x0 && x < r.x1 && y >= r.y0 && y < r.y1;
            if (in && (full.depth[i] != part.depth[i] &&
                       !(std::isinf(full.depth[i]) && std::isinf(part.depth[i]))))
                ++inside_diff;
            if (!in && std::isfinite(part.depth[i])) ++outside_hit;
        }
    CHECK(inside_diff == 0);
    CHECK(outside_hit == 0);
    const PixelRegion bad{0, 0, 200, 10};
    CHECK_THROWS(render(scene, cam, cfg, nullptr, &bad));
}

TEST_CASE("default settings against the reference on a preprocessed dam break",
          "[render][accuracy]") {
    const uint64_t seed = 3;
    const ParticleData data = generate_dam_break(20000, seed);
    const ParticleFrame frame = data.frame();
    PreprocessConfig pc;
    const SurfaceModel m = preprocess(frame, pc);
    REQUIRE(m.thick_count() > 1000);
    Scene scene(m);
    Camera cam = frame_model(m, 4.0 / 3.0);
    cam.eye = cam.target + 0.5 * (cam.eye - cam.target);
    RenderConfig def;
    def.width = 96;
    def.height = 72;
    RenderConfig ref = def;
    ref.reference = true;
    RenderConfig off = def;
    off.offset_culling = 0.0;
    off.interval_skipping = false;
    const Image a = render(scene, cam, def), b = render(scene, cam, ref),
                c = render(scene, cam, off);
    const DepthError e = depth_error(a, b, m.h_avg);
    const DepthError p = depth_error(a, c, m.h_avg);
    INFO("seed " << seed << " thick " << m.thick_count() << " vs reference: median " << e.median
                 << " p99 " << e.p99 << " mismatch " << e.mismatch_fraction << " both "
                 << e.both_hit << "; vs plain path: max " << p.max << " mismatch "
                 << p.mismatch_fraction);
    // Measured (h): vs reference median 0, p99 7.6e-6, 5 of 6912 pixels mismatched (grazing
    // spray), 1242 both hit; vs the plain path max 7.6e-6, mismatch 0.
    CHECK(e.both_hit > 1100);
    CHECK(e.median <= 1e-6);
    CHECK(e.p99 <= 7.5e-5);
    CHECK(e.mismatch_fraction * 6912.0 <= 50.0);
    CHECK(p.max <= 7.5e-5);
    CHECK(p.mismatch_fraction == 0.0);
}

TEST_CASE("packets of primary rays give first_hit's result ray by ray", "[render][optim]") {
    const uint64_t seed = 3;
    const ParticleData data = generate_dam_break(20000, seed);
    PreprocessConfig pc;
    pc.attribute = "speed";
    const SurfaceModel m = preprocess(data.frame(), pc);
    Scene scene(m);
    Camera cam = frame_model(m, 4.0 / 3.0);
    cam.eye = cam.target + 0.5 * (cam.eye - cam.target);
    detail::IntersectParams ip;
    ip.step = 0.1 * m.h_avg;
    ip.offset = 0.5 * m.h_avg;
    ip.iso = m.iso;
    detail::Tracer packets(scene.impl(), ip), single(scene.impl(), ip);
    const Vector3d org = cam.eye - m.origin, fwd = (cam.target - cam.eye).normalized();
    std::mt19937 rng(71);
    std::uniform_real_distribution<double> u(-0.35, 0.35);
    std::bernoulli_distribution lane_on(0.8);
    int rays = 0, hits = 0, differing = 0;
    for (int k = 0; k < 400; ++k) {
        Vector3d dir[detail::kPacket];
        bool valid[detail::kPacket];
        double tfar[detail::kPacket];
        detail::SurfaceHit hit[detail::kPacket];
        detail::QueryCounters qc[detail::kPacket];
        const Vector3d centre = (fwd + draws<Vector3d>(u, rng)).normalized();
        for (int l = 0; l < detail::kPacket; ++l) { // a coherent bundle, some lanes off
            dir[l] = (centre + 0.004 * Vector3d(l % 4, l / 4, 0)).normalized();
            valid[l] = lane_on(rng);
            tfar[l] = l == 5 ? 1.5 * (cam.target - cam.eye).norm() : 1e30; // one short ray
        }
        Vector3d orgs[detail::kPacket];
        for (int l = 0; l < detail::kPacket; ++l)
            orgs[l] = org;
        packets.first_hits(orgs, dir, valid, tfar, true, true, hit, qc);
        for (int l = 0; l < detail::kPacket; ++l) {
            if (!valid[l]) continue;
            detail::QueryCounters q;
            const detail::SurfaceHit s = single.first_hit(org, dir[l], 0.0, tfar[l], true, true, q);
            ++rays;
            hits += s.hit ? 1 : 0;
            if (s.hit != hit[l].hit || s.t != hit[l].t || s.normal != hit[l].normal ||
                s.attribute != hit[l].attribute)
                ++differing;
        }
    }
    INFO("rays " << rays << " hits " << hits << " differing " << differing);
    CHECK(hits > rays / 8); // measured 602 of 2573
    CHECK(differing == 0);  // bit for bit

    // Secondary rays: from the surface points just found (each lane its own origin, offset
    // along the normal as shading does), towards a light and in a cone of AO-like directions;
    // surfaces_occluded answers as surface_occluded does, ray by ray.
    std::vector<std::pair<Vector3d, Vector3d>> surface; // point, normal
    for (int k = 0; k < 3000 && surface.size() < 400; ++k) {
        const Vector3d d = (fwd + draws<Vector3d>(u, rng)).normalized();
        detail::QueryCounters q;
        const detail::SurfaceHit s = single.first_hit(org, d, 0.0, 1e30, true, false, q);
        if (s.hit) surface.emplace_back(org + s.t * d, s.normal);
    }
    REQUIRE(surface.size() >= 200);
    int shadow_rays = 0, occluded = 0, occ_differing = 0;
    const Vector3d to_light = Vector3d(0.3, 1.0, 0.2).normalized();
    for (std::size_t i = 0; i + detail::kPacket <= surface.size(); i += detail::kPacket) {
        for (int cone = 0; cone < 2; ++cone) {
            Vector3d o[detail::kPacket], dir[detail::kPacket];
            bool valid[detail::kPacket], occ[detail::kPacket];
            double tfar[detail::kPacket];
            detail::QueryCounters qc[detail::kPacket];
            for (int l = 0; l < detail::kPacket; ++l) {
                const auto& [x, n] = surface[i + l];
                o[l] = x + 0.1 * m.h_avg * n;
                dir[l] = cone ? (n + draws<Vector3d>(u, rng)).normalized() : to_light;
                valid[l] = lane_on(rng);
                tfar[l] = cone ? 8.0 * m.h_avg : 1e30;
            }
            packets.surfaces_occluded(o, dir, valid, tfar, occ, qc);
            for (int l = 0; l < detail::kPacket; ++l) {
                if (!valid[l]) continue;
                detail::QueryCounters q;
                const bool s = single.surface_occluded(o[l], dir[l], 0.0, tfar[l], q);
                ++shadow_rays;
                occluded += s ? 1 : 0;
                occ_differing += s != occ[l] ? 1 : 0;
            }
        }
    }
    INFO("secondary rays " << shadow_rays << " occluded " << occluded << " differing "
                           << occ_differing);
    CHECK(occluded >= 15); // measured 37 of 638: both answers occur
    CHECK(occluded < shadow_rays / 4);
    CHECK(occ_differing == 0);
    // Whole images: tile size 1 makes every packet a single lane.
    for (RenderMode mode : {RenderMode::Shadows, RenderMode::AO}) {
        RenderConfig a = small_config(mode), b = a;
        a.colour_map = b.colour_map = true;
        a.normals = b.normals = true;
        a.ao_samples = b.ao_samples = 4;
        b.tile_size = 1;
        const Image ia = render(scene, cam, a), ib = render(scene, cam, b);
        CHECK(ia.rgba == ib.rgba);
        CHECK(std::memcmp(ia.depth.data(), ib.depth.data(), ia.depth.size() * sizeof(float)) == 0);
        CHECK(ia.normal == ib.normal);
    }
}

TEST_CASE("every build quality gives the same image", "[render][optim]") {
    // The BVH changes the order in which kernels are reported, which no sum depends on.
    const SurfaceModel m = random_clusters(81, 4, 40, 0.2f);
    const Camera cam = frame_model(m, 96.0 / 72.0);
    const Scene high(m), low(m, {}, BuildQuality::Low), medium(m, {}, BuildQuality::Medium);
    for (RenderMode mode : {RenderMode::AO, RenderMode::Transparent}) {
        RenderConfig cfg = small_config(mode);
        cfg.width = 48;
        cfg.height = 36;
        const Image a = render(high, cam, cfg), b = render(low, cam, cfg),
                    c = render(medium, cam, cfg);
        INFO("mode " << int(mode));
        CHECK(a.rgba == b.rgba);
        CHECK(a.rgba == c.rgba);
        CHECK(std::memcmp(a.depth.data(), b.depth.data(), a.depth.size() * sizeof(float)) == 0);
    }
    CHECK_THROWS_WITH(Scene(m, {}, BuildQuality(7)), Catch::Contains("unknown build quality 7"));
}

TEST_CASE("adaptive sampling fills flat regions from traced neighbours", "[render][optim]") {
    const SurfaceModel m = lattice_scene();
    Scene scene(m);
    const Camera cam = closer(frame_model(m, 4.0 / 3.0), 0.7);
    RenderConfig full = small_config(RenderMode::Shadows), adaptive = full;
    adaptive.adaptive = true;
    RenderStats sf, sa;
    const Image a = render(scene, cam, full, &sf), b = render(scene, cam, adaptive, &sa);
    const MaskDiff d = diff(a, b, m.h_avg);
    INFO("rays " << sa.rays << " of " << sf.rays << " only-one " << d.only_one << " max err/h "
                 << d.max_err << " colour diffs " << d.colour_diff);
    CHECK(sf.rays == 96u * 72u);
    // Measured: 4296 of 6912 rays (a quarter, the refined edges, and each tile's border of
    // traced neighbours), depth off by at most 0.06 h, 70 pixels more than 8/255 off (the
    // lattice's ripples between traced pixels).
    CHECK(sa.rays < 0.7 * sf.rays);
    CHECK(d.only_one == 0); // measured 0: the block has no feature below two pixels
    CHECK(d.max_err <= 0.6);
    CHECK(d.colour_diff <= 700);

    // A pixel's value depends only on where it is: other tile sizes, and bands of rows.
    RenderConfig tiles = adaptive;
    tiles.tile_size = 7;
    const Image c = render(scene, cam, tiles);
    CHECK(c.rgba == b.rgba);
    CHECK(std::memcmp(c.depth.data(), b.depth.data(), b.depth.size() * sizeof(float)) == 0);
    const PixelRegion band{0, 33, 96, 52};
    const Image part = render_region(scene, cam, adaptive, band);
    const std::size_t from = std::size_t(band.y0) * 96;
    CHECK(std::equal(part.rgba.begin(), part.rgba.end(), b.rgba.begin() + 4 * from));
    CHECK(std::equal(part.depth.begin(), part.depth.end(), b.depth.begin() + from));

    // Transparent mode traces every pixel.
    RenderConfig tf = small_config(RenderMode::Transparent), ta = tf;
    ta.adaptive = true;
    CHECK(render(scene, cam, tf).rgba == render(scene, cam, ta).rgba);
}

TEST_CASE("the error-bounded mode picks settings that meet the tolerance", "[render][accuracy]") {
    // The rule: fewer bisections for a looser tolerance, double precision when float's rounding
    // at the farthest hit would not fit, the most precise candidate below every estimate.
    int last_cost = -1;
    for (double T : {1.0, 0.1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-7}) {
        const IntersectionSettings s = settings_for_tolerance(T, 100.0);
        const int cost = s.bisection_iterations + (s.precise ? 100 : 0);
        INFO("tolerance " << T << ": " << s.bisection_iterations << " bisections, precise "
                          << s.precise);
        CHECK(cost >= last_cost);
        CHECK(s.step == 0.1);
        CHECK(s.offset_culling == 0.5);
        last_cost = cost;
    }
    CHECK(settings_for_tolerance(1.0, 100.0).bisection_iterations == 0);
    CHECK(!settings_for_tolerance(1e-3, 100.0).precise);
    CHECK(settings_for_tolerance(1e-3, 1e6).precise); // a far eye: float's rounding is too coarse
    CHECK(settings_for_tolerance(1e-12, 100.0).precise);

    // Renders meet it against the reference, and the stats name the settings used.
    const ParticleData data = generate_dam_break(20000, 3);
    const SurfaceModel m = preprocess(data.frame(), PreprocessConfig{});
    Scene scene(m);
    Camera cam = frame_model(m, 4.0 / 3.0);
    cam.eye = cam.target + 0.5 * (cam.eye - cam.target);
    RenderConfig ref = small_config();
    ref.reference = true;
    const Image b = render(scene, cam, ref);
    for (double T : {3e-2, 3e-3, 1e-4, 1e-6}) {
        RenderConfig cfg = small_config();
        cfg.tolerance = T;
        RenderStats st;
        const Image a = render(scene, cam, cfg, &st);
        const DepthError e = compare_depth(a, b, m.h_avg);
        INFO("tolerance " << T << ": p99 " << e.p99 << " median " << e.median << " mismatch "
                          << e.mismatch_fraction << " bisections "
                          << st.settings.bisection_iterations << " precise "
                          << st.settings.precise);
        CHECK(e.both_hit > 1000);
        CHECK(e.p99 <= T);
        CHECK(st.settings.step == 0.1);
    }
    RenderConfig bad = small_config();
    bad.tolerance = -1.0;
    CHECK_THROWS_AS(render(scene, cam, bad), Error);
}
