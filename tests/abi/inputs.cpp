// Inputs nobody had tried (issue 7), through the C ABI only: non-finite positions and colour
// attributes, empty, degenerate and far-away frames, changing counts and thread counts, concurrent
// callers, duplicate ghosts and ghosts at one rank, and broken neighbour lists. Each either renders what the
// docs say or is refused with a message naming the field; never a silently different image.
#include "abi_test.hpp"
#include "fluidray/fluidray.h"
#include "particles.h"
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <omp.h>
#include <string>
#include <thread>
#include <vector>

using abi_test::Context;
using abi_test::Image;

namespace {

const double inf = std::numeric_limits<double>::infinity();
const double nan_value = std::numeric_limits<double>::quiet_NaN();

// A block of fluid (test_block) and the frame over it: all owned, or the last `ghosts` of them
// passed as ghosts.
struct Block {
    std::vector<test_particle> p;
    fluidray_attribute pressure{};
    fluidray_frame frame; // filled by test_frame (fluidray_frame_init)
    int64_t n = 0;

    explicit Block(int nx = 8, int ny = 8, int nz = 8, double h = 1.0)
        : p(static_cast<std::size_t>(nx) * ny * nz) {
        n = test_block(p.data(), nx, ny, nz, h);
        p.resize(static_cast<std::size_t>(n));
        reset();
    }
    void reset(int64_t ghosts = 0) {
        test_frame(&frame, p.data(), n, &pressure, 1);
        frame.owned_count = n - ghosts;
        frame.ghost_count = ghosts;
    }
};

// The message must name the field; the status must be INVALID_ARGUMENT.
void require_refused(Context& ctx, const fluidray_frame& frame, const std::string& field,
                     const std::string& detail = "") {
    const fluidray_status s = ctx.execute(frame);
    const std::string message = ctx.error();
    INFO("status " << fluidray_status_string(s) << ", message: " << message);
    CHECK(s == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(message.find(field) != std::string::npos);
    if (!detail.empty()) CHECK(message.find(detail) != std::string::npos);
}

// Neighbour rows of the owned particles of a frame of test_particles: every particle (owned
// and ghost) within radius_h * h_i, by brute force, ascending.
struct Rows {
    std::vector<int32_t> offsets{0}, indices;
    void set(fluidray_frame& f) {
        f.neighbour_offsets = {offsets.data(), FLUIDRAY_TYPE_INT32, 1, 0};
        f.neighbour_indices = {indices.data(), FLUIDRAY_TYPE_INT32, 1, 0};
    }
};
Rows brute_force_rows(const std::vector<test_particle>& p, int64_t owned, double radius_h) {
    Rows r;
    for (int64_t i = 0; i < owned; ++i) {
        const double reach = radius_h * p[i].h;
        for (std::size_t j = 0; j < p.size(); ++j) {
            double d2 = 0.0;
            for (int c = 0; c < 3; ++c) {
                const double d = double(p[j].x[c]) - double(p[i].x[c]);
                d2 += d * d;
            }
            if (d2 <= reach * reach) r.indices.push_back(static_cast<int32_t>(j));
        }
        r.offsets.push_back(static_cast<int32_t>(r.indices.size()));
    }
    return r;
}

} // namespace

TEST_CASE("inputs: +Inf and -Inf positions, owned or ghost, are refused naming the index",
          "[abi][inputs]") {
    Context ctx;
    Block b;
    const int64_t ghosts = 40;
    b.reset(ghosts);
    const Image reference = ctx.render(b.frame);
    REQUIRE(reference.covered() > 0);
    for (double value : {inf, -inf})
        for (int64_t index : {int64_t{5}, b.n - ghosts + 3}) {
            const int component = static_cast<int>(index % 3);
            INFO("position[" << index << "][" << component << "] = " << value);
            const float saved = b.p[index].x[component];
            b.p[index].x[component] = static_cast<float>(value);
            require_refused(ctx, b.frame, "frame->position",
                            "index " + std::to_string(index) + " (component " +
                                std::to_string(component) + ")");
            b.p[index].x[component] = saved;
            // The failed frame left nothing behind: the same frame renders the same image.
            CHECK(ctx.render(b.frame) == reference);
        }
}

TEST_CASE("inputs: NaN and Inf in an attribute nobody colours by change nothing",
          "[abi][inputs]") {
    Block b;
    SECTION("no colour map: the attribute is not read") {
        Context ctx;
        const Image reference = ctx.render(b.frame);
        for (double value : {nan_value, inf, -inf}) {
            b.p[17].pressure = static_cast<float>(value);
            CHECK(ctx.render(b.frame) == reference);
        }
    }
    SECTION("colouring by another attribute") {
        Context ctx(64, 48, "pressure");
        std::vector<double> junk(static_cast<std::size_t>(b.n), 1.0);
        fluidray_attribute both[2] = {b.pressure,
                                      {"junk", {junk.data(), FLUIDRAY_TYPE_FLOAT64, 1, 0}}};
        b.frame.attributes = both;
        b.frame.attribute_count = 2;
        const Image reference = ctx.render(b.frame);
        for (double value : {nan_value, inf, -inf}) {
            junk[17] = value;
            CHECK(ctx.render(b.frame) == reference);
        }
        // Without the junk attribute at all: the same image.
        b.frame.attribute_count = 1;
        CHECK(ctx.render(b.frame) == reference);
    }
}

TEST_CASE("inputs: all particles at one point render the surface of one particle there",
          "[abi][inputs]") {
    // 40 coincident particles: every neighbourhood is degenerate, so every kernel is the
    // isolated sphere with coefficient 1/40 and the field sums to that of one particle.
    Block b(4, 4, 4, 0.5);
    for (test_particle& q : b.p)
        q.x[0] = 1.0f, q.x[1] = 2.0f, q.x[2] = 3.0f;
    for (int kinds : {1, 0}) {
        INFO("kinds " << (kinds ? "from the solver" : "classified"));
        Context all, one;
        test_frame(&b.frame, b.p.data(), b.n, &b.pressure, kinds);
        const Image img = all.render(b.frame);
        test_frame(&b.frame, b.p.data(), 1, &b.pressure, kinds);
        const Image single = one.render(b.frame);
        // Measured: 216 of 3072 pixels covered; 66 pixels differ from the single particle by
        // one byte (the 40-term sum rounds differently), with solver kinds and without.
        CHECK(img.covered() > 100);
        const abi_test::ImageDiff d = abi_test::compare(img, single);
        CHECK(d.pixels <= 660);
        CHECK(d.max_byte <= 2);
    }
}

namespace {
// A particle with double positions (float positions cannot hold 1e7 + 1e-4).
struct FarParticle {
    double x[3];
    float v[3];
    double h;
    int32_t kind;
};

fluidray_frame far_frame(const std::vector<FarParticle>& v) {
    fluidray_frame f;
    fluidray_frame_init(&f);
    const int64_t stride = sizeof(FarParticle);
    f.owned_count = static_cast<int64_t>(v.size());
    f.position = {v[0].x, FLUIDRAY_TYPE_FLOAT64, 3, stride};
    f.velocity = {v[0].v, FLUIDRAY_TYPE_FLOAT32, 3, stride};
    f.smoothing_length = {&v[0].h, FLUIDRAY_TYPE_FLOAT64, 1, stride};
    f.kind = {&v[0].kind, FLUIDRAY_TYPE_INT32, 1, stride};
    return f;
}
} // namespace

TEST_CASE("inputs: a frame 1e7 from the origin with h = 1e-3 renders as at the origin",
          "[abi][inputs]") {
    // The model is stored in float relative to its origin and the camera is taken to model
    // coordinates in double, so moving the frame by 1e7 (2e-9 rounding of the positions, 2e-6
    // h) changes nothing visible. Positions are jittered by 0.05 spacing so that no pair sits
    // exactly on a decision radius (lattice pairs at 0.8 h are, and rounding flips them).
    Block b(8, 8, 8, 1e-3);
    std::vector<FarParticle> near(b.p.size()), far(b.p.size());
    for (std::size_t i = 0; i < b.p.size(); ++i) {
        FarParticle q{};
        for (int c = 0; c < 3; ++c) {
            q.x[c] = b.p[i].x[c] + 2e-5 * std::sin(12.9898 * double(i) + 78.233 * c);
            q.v[c] = b.p[i].v[c];
        }
        q.h = b.p[i].h;
        q.kind = b.p[i].kind;
        near[i] = q;
        for (int c = 0; c < 3; ++c)
            q.x[c] = 1e7 + near[i].x[c];
        far[i] = q;
    }
    Context a, c;
    const Image at_origin = a.render(far_frame(near));
    const Image far_away = c.render(far_frame(far));
    REQUIRE(at_origin.covered() > 300); // measured 545 of 3072
    // Measured: identical images. A float model in world coordinates would lose everything
    // (float spacing at 1e7 is 1, a thousand h).
    const abi_test::ImageDiff d = abi_test::compare(at_origin, far_away);
    CHECK(d.pixels <= 5);
    CHECK(d.max_byte <= 2);
}

TEST_CASE("inputs: the particle count may grow and shrink between calls", "[abi][inputs]") {
    Context ctx(64, 48, "pressure");
    for (int size : {6, 9, 5, 9}) {
        INFO(size << "^3 block");
        Block b(size, size, size, 1.0);
        const Image img = ctx.render(b.frame);
        Context fresh(64, 48, "pressure");
        CHECK(img == fresh.render(b.frame));
        fluidray_info info;
        REQUIRE(fluidray_get_info(ctx.get(), &info) == FLUIDRAY_SUCCESS);
        CHECK(info.last_owned == b.n);
    }
}

TEST_CASE("inputs: omp_set_num_threads between calls changes neither the image nor the "
          "solver's setting",
          "[abi][inputs]") {
    Context ctx(64, 48, "pressure", 0); // threads 0: OpenMP's default at each call
    Block b;
    const int saved = omp_get_max_threads();
    omp_set_num_threads(1);
    const Image reference = ctx.render(b.frame);
    CHECK(omp_get_max_threads() == 1);
    for (int threads : {2, 3, 1, 2}) {
        omp_set_num_threads(threads);
        CHECK(ctx.render(b.frame) == reference);
        CHECK(omp_get_max_threads() == threads); // fluidray restores what the solver set
    }
    omp_set_num_threads(saved);
}

TEST_CASE("inputs: two threads calling one context are serialised", "[abi][inputs]") {
    Block b;
    Image reference;
    {
        Context serial(64, 48, "pressure");
        reference = serial.render(b.frame);
    }
    Context ctx(64, 48, "pressure");
    fluidray_status a[3], c[3];
    // Thread 1 executes three times; thread 2 executes, renders again and executes; each call
    // holds the context's lock, so every call sees a consistent context.
    std::thread one([&] {
        for (fluidray_status& s : a)
            s = ctx.execute(b.frame);
    });
    std::thread two([&] {
        c[0] = ctx.execute(b.frame);
        c[1] = fluidray_render_again(ctx.get());
        c[2] = ctx.execute(b.frame);
    });
    one.join();
    two.join();
    INFO(ctx.error());
    for (int k = 0; k < 3; ++k) {
        CHECK(a[k] == FLUIDRAY_SUCCESS);
        CHECK(c[k] == FLUIDRAY_SUCCESS);
    }
    CHECK(ctx.image() == reference);
    fluidray_info info;
    REQUIRE(fluidray_get_info(ctx.get(), &info) == FLUIDRAY_SUCCESS);
    CHECK(info.execute_calls == 5);
    CHECK(info.frames_rendered == 6);
}

TEST_CASE("inputs: ghosts that duplicate a particle are refused, distinct ghosts accepted",
          "[abi][inputs]") {
    // Rule (docs/ABI.md): a ghost at the exact position of an owned particle or of another
    // ghost would be counted twice in every neighbourhood, a silently different surface, so
    // the frame is refused naming both indices.
    Context ctx;
    Block b;
    const int64_t n = b.n;
    b.reset(30); // the last 30 particles as ghosts: distinct, accepted
    const Image reference = ctx.render(b.frame);
    std::vector<test_particle> p = b.p;
    p.push_back(p[12]); // a copy of owned particle 12 as one more ghost
    fluidray_attribute pressure;
    test_frame(&b.frame, p.data(), n + 1, &pressure, 1);
    b.frame.owned_count = n - 30;
    b.frame.ghost_count = 31;
    require_refused(ctx, b.frame, "frame->position",
                    "ghost at index " + std::to_string(n) + " has the exact position of owned "
                    "particle 12");
    p.back() = p[n - 1]; // a copy of the last ghost
    require_refused(ctx, b.frame, "frame->position",
                    "ghosts at index " + std::to_string(n - 1) + " and " + std::to_string(n));
    b.reset(30);
    CHECK(ctx.render(b.frame) == reference);
}

TEST_CASE("inputs: at one rank every ghost is a periodic image, left out, marked or not",
          "[abi][inputs][issue19]") {
    // One rank: a ghost can only be another copy of an owned particle (another rank's particle
    // would name an owner in the communicator), that is a periodic image; images are left out
    // at every rank count, so a periodic face is closed the same at 1, 2 and 3 ranks (the
    // multi-rank side: parallel.preprocess.np{1,2,3}.ghosts.periodic.unmarked.full). Before
    // issue 19 unmarked ghosts were used as neighbours at one rank (an open face).
    Block b(8, 8, 8, 1.0);
    const float period = 8 * 0.4f; // the block's extent in x: one lattice step across the face
    std::vector<test_particle> p = b.p;
    std::vector<int32_t> owner, periodic;
    std::vector<int64_t> index, id;
    for (int64_t i = 0; i < b.n; ++i)
        id.push_back(i);
    for (int64_t i = 0; i < b.n; ++i)
        if (b.p[static_cast<std::size_t>(i)].x[0] < 1.25f) { // images beyond the +x face
            test_particle q = b.p[static_cast<std::size_t>(i)];
            q.x[0] += period;
            p.push_back(q);
            owner.push_back(0);
            periodic.push_back(1);
            index.push_back(i);
            id.push_back(i);
        }
    const auto ghosts = static_cast<int64_t>(owner.size());
    REQUIRE(ghosts > 50);
    Context ctx;
    const Image plain = ctx.render(b.frame); // the owned particles alone
    fluidray_attribute pressure;
    fluidray_frame f;
    auto frame = [&] {
        test_frame(&f, p.data(), static_cast<int64_t>(p.size()), &pressure, 1);
        f.owned_count = b.n;
        f.ghost_count = ghosts;
    };
    frame(); // unmarked, no owners
    CHECK(ctx.render(f) == plain);
    frame(); // marked
    f.ghost_periodic = {periodic.data(), FLUIDRAY_TYPE_INT32, 1, 0};
    CHECK(ctx.render(f) == plain);
    frame(); // with owners (this rank, marked)
    f.ghost_owner = {owner.data(), FLUIDRAY_TYPE_INT32, 1, 0};
    f.ghost_owner_index = {index.data(), FLUIDRAY_TYPE_INT64, 1, 0};
    f.ghost_periodic = {periodic.data(), FLUIDRAY_TYPE_INT32, 1, 0};
    CHECK(ctx.render(f) == plain);
    frame(); // by global id (API 0.6)
    f.particle_id = {id.data(), FLUIDRAY_TYPE_INT64, 1, 0};
    CHECK(ctx.render(f) == plain);

    // A layer of ghosts that are not images (a piece of a larger fluid handed to a one-rank
    // context) is left out just the same: the image is that of the owned particles, whatever
    // the layer's width.
    Block wide(16, 8, 8, 1.0);
    auto render_with_layer = [&](double w) {
        std::vector<test_particle> q;
        for (const test_particle& r : wide.p)
            if (r.x[0] < 3.0f) q.push_back(r);
        const auto owned = static_cast<int64_t>(q.size());
        for (const test_particle& r : wide.p)
            if (r.x[0] >= 3.0f && r.x[0] < 3.0 + w) q.push_back(r);
        fluidray_frame g;
        test_frame(&g, q.data(), static_cast<int64_t>(q.size()), &pressure, 0);
        g.owned_count = owned;
        g.ghost_count = static_cast<int64_t>(q.size()) - owned;
        return ctx.render(g);
    };
    const Image owned_only = render_with_layer(0.0);
    CHECK(render_with_layer(100.0) == owned_only);
    CHECK(render_with_layer(1.0) == owned_only);
}

TEST_CASE("inputs: complete neighbour rows give the image of fluidray's own search",
          "[abi][inputs]") {
    Context ctx;
    Block b;
    // Two smoothing lengths, so that rows are complete but not symmetric (a particle with the
    // larger h lists ones that do not list it back).
    for (std::size_t i = 0; i < b.p.size(); ++i)
        b.p[i].h = i % 3 == 0 ? 1.1 : 1.0;
    const Image own = ctx.render(b.frame);
    SECTION("rows of exactly 1.25 h_i, ascending") {
        Rows rows = brute_force_rows(b.p, b.n, 1.25);
        rows.set(b.frame);
        // Measured: identical (sums over the same neighbours in the same order).
        CHECK(ctx.render(b.frame) == own);
    }
    SECTION("rows holding more (2 h_i), reversed") {
        Rows rows = brute_force_rows(b.p, b.n, 2.0);
        for (int64_t i = 0; i < b.n; ++i)
            std::reverse(rows.indices.begin() + rows.offsets[i],
                         rows.indices.begin() + rows.offsets[i + 1]);
        rows.set(b.frame);
        // Measured: 0 pixels differ; sums in another order may round differently.
        const abi_test::ImageDiff d = abi_test::compare(ctx.render(b.frame), own);
        CHECK(d.pixels <= 10);
        CHECK(d.max_byte <= 2);
    }
}

TEST_CASE("inputs: neighbour rows that miss neighbours, repeat indices or are half lists are "
          "refused",
          "[abi][inputs]") {
    Context ctx;
    Block big;       // 400 rows: a seeded sample of 256 of them is checked for completeness
    Block small(6, 6, 6, 1.0); // 150 rows: all of them are checked
    const Image reference = ctx.render(big.frame);
    const Rows complete = brute_force_rows(big.p, big.n, 1.25);
    const Rows small_complete = brute_force_rows(small.p, small.n, 1.25);
    auto drop_entries = [](const Rows& in, auto drop) {
        Rows out;
        for (std::size_t i = 0; i + 1 < in.offsets.size(); ++i) {
            for (int32_t k = in.offsets[i]; k < in.offsets[i + 1]; ++k)
                if (!drop(static_cast<int32_t>(i), in.indices[k], k - in.offsets[i],
                          in.offsets[i + 1] - in.offsets[i]))
                    out.indices.push_back(in.indices[k]);
            out.offsets.push_back(static_cast<int32_t>(out.indices.size()));
        }
        return out;
    };
    SECTION("every row misses its last neighbour") {
        Rows rows = drop_entries(complete, [](int32_t i, int32_t j, int32_t k, int32_t len) {
            return k == len - 1 && j != i;
        });
        rows.set(big.frame);
        require_refused(ctx, big.frame, "frame->neighbour_indices", "misses particle");
    }
    SECTION("one row of a small frame misses one neighbour") {
        const int32_t gone = small_complete.indices[small_complete.offsets[77]] == 77
                                 ? small_complete.indices[small_complete.offsets[77] + 1]
                                 : small_complete.indices[small_complete.offsets[77]];
        Rows rows = drop_entries(small_complete, [&](int32_t i, int32_t j, int32_t, int32_t) {
            return i == 77 && j == gone;
        });
        rows.set(small.frame);
        require_refused(ctx, small.frame, "frame->neighbour_indices",
                        "the row of particle 77 misses particle " + std::to_string(gone));
    }
    SECTION("one row repeats an index") {
        Rows rows = complete;
        const int32_t at = rows.offsets[333] + 2;
        rows.indices.insert(rows.indices.begin() + at, rows.indices[at]);
        for (std::size_t i = 334; i < rows.offsets.size(); ++i)
            ++rows.offsets[i];
        rows.set(big.frame);
        require_refused(ctx, big.frame, "frame->neighbour_indices",
                        "repeats index " + std::to_string(rows.indices[at]) +
                            " in the row of particle 333");
    }
    SECTION("half lists: each pair once") {
        Rows rows = drop_entries(complete,
                                 [](int32_t i, int32_t j, int32_t, int32_t) { return j < i; });
        rows.set(big.frame);
        require_refused(ctx, big.frame, "frame->neighbour_indices", "half list");
    }
    // Nothing of the refused frame stays behind.
    big.reset();
    CHECK(ctx.render(big.frame) == reference);
}

TEST_CASE("inputs: a frame without particles renders an empty image", "[abi][inputs]") {
    // A drained tank (issue 13): SUCCESS and background only, also after a frame with
    // particles, whose image must not stay.
    Context ctx(64, 48, "pressure");
    fluidray_frame empty;
    fluidray_frame_init(&empty);
    const Image blank = ctx.render(empty);
    CHECK(blank.covered() == 0);
    Block b;
    CHECK(ctx.render(b.frame).covered() > 300); // measured 545
    CHECK(ctx.render(empty) == blank);
    fluidray_info info;
    REQUIRE(fluidray_get_info(ctx.get(), &info) == FLUIDRAY_SUCCESS);
    CHECK(info.last_owned == 0);
    CHECK(info.last_particles == 0);
}

TEST_CASE("inputs: NaN and Inf in the colour-mapped attribute are refused up front",
          "[abi][inputs]") {
    // Also when nothing is rendered (no output, no keep_image): the argument checks find it.
    Block b;
    for (int keep : {1, 0}) {
        Context ctx(64, 48, "pressure");
        REQUIRE(fluidray_set_keep_image(ctx.get(), keep) == FLUIDRAY_SUCCESS);
        REQUIRE(ctx.execute(b.frame) == FLUIDRAY_SUCCESS);
        for (double value : {nan_value, inf, -inf}) {
            INFO("keep_image " << keep << ", pressure[17] = " << value);
            b.p[17].pressure = static_cast<float>(value);
            require_refused(ctx, b.frame, "pressure", "index 17");
            b.p[17].pressure = 1.0f;
            CHECK(ctx.execute(b.frame) == FLUIDRAY_SUCCESS);
        }
    }
}
