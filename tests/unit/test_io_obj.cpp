// OBJ reader: v/f lines in every index form, negative indices, fan triangulation, errors.
#include "fluidray/error.hpp"
#include "fluidray/io.hpp"
#include <catch2/catch.hpp>
#include <string>

using namespace fluidray;

namespace {
std::string fixture(const std::string& name) {
    return std::string(FLUIDRAY_TEST_DATA) + "/io/" + name;
}
} // namespace

TEST_CASE("OBJ triangle, quad (v/vt/vn) and pentagon (negative v//vn) fan-triangulate",
          "[io][obj]") {
    const TriangleMesh m = read_obj(fixture("quad.obj"));
    REQUIRE(m.vertices.size() == 9);
    REQUIRE(m.indices.size() == 3 * (1 + 2 + 3));
    const std::vector<uint32_t> expect = {0, 1, 2, 0, 1, 2, 0, 2, 3, 4, 5, 6, 4, 6, 7, 4, 7, 8};
    CHECK(m.indices == expect);
    CHECK(m.vertices[8] == Eigen::Vector3f(0.5f, 1.5f, 1.0f)); // exact in text and float
}

TEST_CASE("OBJ errors name the file and line", "[io][obj][errors]") {
    try {
        read_obj(fixture("bad_index.obj"));
        FAIL("accepted an out-of-range face index");
    } catch (const Error& e) {
        INFO(e.what());
        CHECK(e.stage() == Stage::IO);
        CHECK(std::string(e.what()).find("bad_index.obj: line 4") != std::string::npos);
        CHECK(std::string(e.what()).find("out of range") != std::string::npos);
    }
    CHECK_THROWS_AS(read_obj(fixture("missing.obj")), Error);
    CHECK_THROWS_AS(read_obj(fixture("points.xyz")), Error); // no faces
}
