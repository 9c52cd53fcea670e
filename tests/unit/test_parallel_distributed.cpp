// lib/parallel without MPI: the row bands tile the image exactly once, a single-process gather
// reproduces the frame, all_or_none passes errors through, render_distributed of
// one process equals render(), and a band's own image equals its rows of the whole image.
#include "fluidray/error.hpp"
#include "fluidray/preprocess.hpp"
#include "parallel/communicator.hpp"
#include "parallel/distributed.hpp"
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

using namespace fluidray;

TEST_CASE("row bands cover every pixel row exactly once", "[parallel]") {
    for (int size = 1; size <= 7; ++size)
        for (int height : {1, 2, 3, 5, 17, 64, 1080}) {
            std::vector<int> owner(static_cast<std::size_t>(height), -1);
            for (int rank = 0; rank < size; ++rank)
                for (const PixelRegion& r : rank_regions(33, height, rank, size)) {
                    CHECK(r.x0 == 0);
                    CHECK(r.x1 == 33);
                    for (int y = r.y0; y < r.y1; ++y) {
                        INFO("size " << size << " height " << height << " row " << y);
                        CHECK(owner[static_cast<std::size_t>(y)] == -1);
                        owner[static_cast<std::size_t>(y)] = rank;
                    }
                }
            for (int y = 0; y < height; ++y) {
                INFO("size " << size << " height " << height << " row " << y);
                CHECK(owner[static_cast<std::size_t>(y)] >= 0);
            }
        }
    // With enough rows every rank gets work, several bands each.
    CHECK(rank_regions(10, 1080, 3, 4).size() == 4);
    CHECK(rank_regions(0, 10, 0, 1).empty());
}

TEST_CASE("a single-process gather reproduces the frame in doubles", "[parallel]") {
    std::vector<float> pos = {0, 0, 0, 1, 2, 3, -4, 5.5f, 6};
    std::vector<float> vel = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    std::vector<int64_t> kind = {0, 3, 1};
    std::vector<double> speed = {0.5, 1.5, 2.5};
    ParticleFrame f;
    f.count = 3;
    f.position = ArrayView::of(pos.data(), 3);
    f.velocity = ArrayView::of(vel.data(), 3);
    f.constant_h = 0.25;
    f.kind = ArrayView::of(kind.data(), 1);
    f.attributes.push_back({"Speed", ArrayView::of(speed.data(), 1)});
    const Communicator none = Communicator::none();
    const GatheredFrame g = gather_frame(f, "speed", none);
    REQUIRE(g.count == 3);
    CHECK(g.position == std::vector<double>(pos.begin(), pos.end()));
    CHECK(g.velocity == std::vector<double>(vel.begin(), vel.end()));
    CHECK(g.smoothing_length.empty());
    CHECK(g.constant_h == 0.25);
    CHECK(g.kind == std::vector<int32_t>{0, 3, 1});
    CHECK(g.attribute_name == "speed");
    CHECK(g.attribute == speed);
    const ParticleFrame v = g.frame();
    CHECK(v.count == 3);
    CHECK(v.position.vec3(2).isApprox(Eigen::Vector3d(-4, 5.5, 6)));
    CHECK(v.h(1) == 0.25);
    REQUIRE(v.find_attribute("speed") != nullptr);
    CHECK(v.find_attribute("speed")->view.get(2) == 2.5);
    // No attribute asked for: none carried.
    CHECK(gather_frame(f, "", none).attribute.empty());
}

TEST_CASE("without MPI, all_or_none passes the local outcome through", "[parallel]") {
    const Communicator none = Communicator::none();
    CHECK_FALSE(none.parallel());
    CHECK(none.threads(3) == 3);
    CHECK(none.threads(0) >= 1);
    CHECK_NOTHROW(all_or_none(none, [] {}));
    try {
        all_or_none(none, [] { throw Error(Stage::Render, "boom"); });
        FAIL("no exception");
    } catch (const Error& e) {
        CHECK(e.stage() == Stage::Render);
        CHECK(e.code() == ErrorCode::Render);
        CHECK(e.rank() == -1);
        CHECK(e.message() == "boom");
        CHECK(std::string(e.what()) == "render: boom");
    }
    CHECK_FALSE(Communicator::from_fortran(-1).mpi);
}

TEST_CASE("render_distributed of one process is render() of the whole image", "[parallel]") {
    std::vector<double> pos;
    for (int z = 0; z < 6; ++z)
        for (int y = 0; y < 5; ++y)
            for (int x = 0; x < 9; ++x)
                for (double c : {0.4 * x, 0.4 * y, 0.4 * z})
                    pos.push_back(c);
    ParticleFrame f;
    f.count = pos.size() / 3;
    f.position = ArrayView::of(pos.data(), 3);
    f.constant_h = 1.0;
    const SurfaceModel model = preprocess(f);
    const Scene scene(model);
    RenderConfig rc;
    rc.width = 40;
    rc.height = 30;
    rc.mode = RenderMode::Shadows;
    const AABB b = model.bounds_all();
    const Camera cam = Camera::frame(model.origin + b.lo.cast<double>(),
                                     model.origin + b.hi.cast<double>(), 40.0 / 30.0);
    RenderStats plain;
    const Image a = render(scene, cam, rc, &plain);
    DistributedRenderStats dist;
    const Image d = render_distributed(scene, cam, rc, Communicator::none(), &dist, true);
    CHECK(d.rgba == a.rgba);
    CHECK(d.depth == a.depth);
    CHECK(dist.render.rays == plain.rays);
    CHECK(render_distributed(scene, cam, rc, Communicator::none()).depth.empty());

    // Each band renders into an image of its own size, equal to the band's rows of the whole
    // image (AO and shadow seeds follow the full image's pixel index): what every rank sends.
    rc.mode = RenderMode::AO;
    const Image whole = render(scene, cam, rc);
    std::size_t rows = 0;
    for (const PixelRegion& r : rank_regions(40, 30, 1, 3)) {
        const Image band = render_region(scene, cam, rc, r);
        REQUIRE(band.width == 40);
        REQUIRE(band.height == r.y1 - r.y0);
        rows += static_cast<std::size_t>(band.height);
        const std::size_t from = static_cast<std::size_t>(r.y0) * 40;
        CHECK(std::equal(band.rgba.begin(), band.rgba.end(), whole.rgba.begin() + 4 * from));
        CHECK(std::equal(band.depth.begin(), band.depth.end(), whole.depth.begin() + from));
    }
    CHECK(rows == 10); // bands 1, 4, 7, 10 of 12 over 30 rows: 3 + 2 + 3 + 2
}
