// Particle file readers: VTK legacy (ASCII/binary, POLYDATA/UNSTRUCTURED_GRID, SCALARS,
// VECTORS, FIELD, every scalar type), PLY (ascii/binary), CSV; broken files give one clear
// IO error; the shared SPlisHSPlasH frame reads plausibly.
#include "fluidray/error.hpp"
#include "fluidray/io.hpp"
#include "skip.hpp"
#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <string>
#include <sys/stat.h>
#include <vector>

using namespace fluidray;

namespace {

std::string fixture(const std::string& name) {
    return std::string(FLUIDRAY_TEST_DATA) + "/io/" + name;
}

const double P[5][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1.5, -2.25, 3.125}};
const double V[5][3] = {{1, 0, 0}, {0, 2, 0}, {0, 0, -3}, {3, 4, 0}, {0.5, 0.25, -0.125}};
const double H[5] = {0.1, 0.2, 0.3, 0.4, 0.5};
const int K[5] = {0, 1, 2, 3, 0};
const double RHO[5] = {1000.0, 1001.5, 999.25, 1002.0, 998.0};

const std::vector<double>* attribute(const ParticleData& d, const std::string& name) {
    for (std::size_t i = 0; i < d.attribute_names.size(); ++i)
        if (d.attribute_names[i] == name) return &d.attributes[i];
    return nullptr;
}

// The fixtures' positions, velocities and scalars are dyadic, exact in float32 and in text:
// they must read back exactly (measured: exact). Smoothing lengths 0.1 ... 0.5 stored as
// float32 read back to float rounding (measured 4.0e-8 relative).
constexpr double tol = 0.0;
constexpr double h_tol = 1e-7;

void check_positions(const ParticleData& d) {
    REQUIRE(d.count() == 5);
    for (int i = 0; i < 5; ++i)
        for (int c = 0; c < 3; ++c)
            CHECK(d.position[3 * i + c] == Approx(P[i][c]).margin(tol));
}
void check_velocity(const ParticleData& d) {
    REQUIRE(d.velocity.size() == 15);
    for (int i = 0; i < 5; ++i)
        for (int c = 0; c < 3; ++c)
            CHECK(d.velocity[3 * i + c] == Approx(V[i][c]).margin(tol));
}
void check_h(const ParticleData& d) {
    REQUIRE(d.smoothing_length.size() == 5);
    for (int i = 0; i < 5; ++i)
        CHECK(d.smoothing_length[i] == Approx(H[i]).epsilon(h_tol));
}
void check_kind(const ParticleData& d) {
    REQUIRE(d.kind.size() == 5);
    for (int i = 0; i < 5; ++i)
        CHECK(d.kind[i] == K[i]);
}
void check_scalar(const ParticleData& d, const std::string& name, const double* expect) {
    const auto* a = attribute(d, name);
    INFO("attribute " << name);
    REQUIRE(a != nullptr);
    REQUIRE(a->size() == 5);
    for (int i = 0; i < 5; ++i)
        CHECK((*a)[i] == Approx(expect[i]).epsilon(1e-15)); // measured exact (speeds: sqrt)
}
void check_speed(const ParticleData& d, const std::string& name) {
    double speed[5];
    for (int i = 0; i < 5; ++i)
        speed[i] = std::sqrt(V[i][0] * V[i][0] + V[i][1] * V[i][1] + V[i][2] * V[i][2]);
    check_scalar(d, name, speed);
}

void require_io_error(const std::string& name, const std::string& needle) {
    const std::string path = fixture(name);
    try {
        read_particles(path);
        FAIL("read_particles accepted " << name << "; expected an error mentioning '" << needle
                                        << "'");
    } catch (const Error& e) {
        const std::string what = e.what();
        INFO(what);
        CHECK(e.stage() == Stage::IO);
        CHECK(what.find(name) != std::string::npos);
        CHECK(what.find(needle) != std::string::npos);
        CHECK(what.find('\n') == std::string::npos);
    }
}

} // namespace

TEST_CASE("VTK ASCII POLYDATA: SCALARS with lookup tables, VECTORS, cells skipped", "[io][vtk]") {
    const ParticleData d = read_particles(fixture("poly_ascii.vtk"));
    check_positions(d);
    check_velocity(d);
    check_h(d);
    check_kind(d);
    check_scalar(d, "density", RHO);
    check_speed(d, "velocity");
    CHECK(attribute(d, "cellvalue") == nullptr);
}

TEST_CASE("VTK BINARY POLYDATA with double points reads like the ASCII file", "[io][vtk]") {
    const ParticleData d = read_particles(fixture("poly_binary.vtk"));
    check_positions(d);
    check_velocity(d);
    check_h(d);
    check_kind(d);
    check_scalar(d, "density", RHO);
    CHECK(attribute(d, "cellvalue") == nullptr);
}

TEST_CASE("VTK UNSTRUCTURED_GRID with FIELD blocks, in ASCII and BINARY", "[io][vtk]") {
    for (const char* name : {"ugrid_ascii.vtk", "ugrid_binary.vtk"}) {
        INFO(name);
        const ParticleData d = read_particles(fixture(name));
        check_positions(d);
        check_velocity(d);
        check_scalar(d, "density", RHO);
        const double ids[5] = {7, 8, 9, 10, 4000000000.0};
        check_scalar(d, "id", ids);
        CHECK(d.smoothing_length.empty());
        CHECK(d.kind.empty());
        CHECK(attribute(d, "cellid") == nullptr);
        CHECK(attribute(d, "TIME") == nullptr);
        if (std::string(name) == "ugrid_ascii.vtk")
            check_speed(d, "force"); // SCALARS with 3 components
    }
}

TEST_CASE("VTK 5.1 OFFSETS/CONNECTIVITY cells and METADATA are skipped", "[io][vtk]") {
    for (const char* name : {"ugrid_v51_binary.vtk", "ugrid_v51_ascii.vtk"}) {
        INFO(name);
        const ParticleData d = read_particles(fixture(name));
        check_positions(d);
        check_velocity(d);
        check_h(d);
    }
}

TEST_CASE("VTK binary FIELD arrays of every scalar type are big-endian", "[io][vtk]") {
    const ParticleData d = read_particles(fixture("types_binary.vtk"));
    check_positions(d);
    const std::vector<std::pair<std::string, std::vector<double>>> expect = {
        {"char", {-3, -2, 0, 1, 127}},
        {"unsigned_char", {0, 1, 2, 200, 255}},
        {"short", {-30000, -1, 0, 1, 30000}},
        {"unsigned_short", {0, 1, 2, 60000, 65535}},
        {"int", {-2000000000, -1, 0, 1, 2000000000}},
        {"unsigned_int", {0, 1, 2, 3, 4000000000.0}},
        {"long", {-5000000000.0, -1, 0, 1, 5000000000.0}},
        {"unsigned_long", {0, 1, 2, 3, 10000000000.0}},
        {"vtktypeint64", {-7, -1, 0, 1, 7000000000.0}},
        {"vtktypeuint64", {0, 1, 2, 3, 8000000000.0}},
        {"float", {-1.5, -0.25, 0.0, 0.5, 3.0e10}},
        {"double", {-1.0e-300, -0.125, 0.0, 1.0 / 3.0, 1.0e300}},
    };
    for (const auto& [type, values] : expect) {
        INFO(type);
        const auto* a = attribute(d, "a_" + type);
        REQUIRE(a != nullptr);
        for (int i = 0; i < 5; ++i)
            CHECK((*a)[i] == Approx(values[i]).epsilon(1e-7)); // float 3e10: 3.4e-8 measured
    }
}

TEST_CASE("PLY ascii, binary little-endian (lists skipped) and big-endian", "[io][ply]") {
    for (const char* name : {"points_ascii.ply", "points_le.ply", "points_be.ply"}) {
        INFO(name);
        const ParticleData d = read_particles(fixture(name));
        check_positions(d);
        check_velocity(d);
        check_h(d);
        check_scalar(d, "density", RHO);
        if (std::string(name) != "points_be.ply") check_kind(d);
        CHECK(attribute(d, "vertex_indices") == nullptr);
        CHECK(attribute(d, "extra") == nullptr);
        CHECK(attribute(d, "red") == nullptr);
    }
}

TEST_CASE("CSV with x,y,z / position_x / ParaView Points:0 headers", "[io][csv]") {
    {
        const ParticleData d = read_particles(fixture("points.csv"));
        check_positions(d);
        check_velocity(d);
        check_h(d);
        check_kind(d);
        double p[5];
        for (int i = 0; i < 5; ++i)
            p[i] = RHO[i] - 1000;
        check_scalar(d, "pressure", p);
        check_speed(d, "v");
    }
    {
        const ParticleData d = read_particles(fixture("paraview.csv"));
        check_positions(d);
        check_velocity(d);
        check_h(d);
        check_scalar(d, "Density", RHO);
        check_speed(d, "Velocity");
    }
    {
        const ParticleData d = read_particles(fixture("named.csv"));
        check_positions(d);
        check_velocity(d);
        check_h(d);
    }
}

TEST_CASE("ParticleData::frame gives views that validate and read back", "[io]") {
    const ParticleData d = read_particles(fixture("points.csv"));
    ParticleFrame f = d.frame();
    REQUIRE(f.count == 5);
    REQUIRE_NOTHROW(validate(f));
    CHECK(f.position.vec3(4).isApprox(Eigen::Vector3d(1.5, -2.25, 3.125)));
    CHECK(f.h(2) == 0.3); // text parsed to the nearest double: exact
    CHECK(f.kind.get_int(3) == 3);
    REQUIRE(f.find_attribute("PRESSURE") != nullptr);
    CHECK(f.find_attribute("pressure")->view.get(1) == 1.5);

    const ParticleData u = read_particles(fixture("ugrid_binary.vtk"));
    REQUIRE_THROWS_AS(validate(u.frame()), Error); // no h and no constant
    const ParticleFrame g = u.frame(0.04);
    REQUIRE_NOTHROW(validate(g));
    CHECK(g.h(0) == 0.04);
}

TEST_CASE("extensions are matched case-insensitively", "[io]") {
    // Copy a fixture to an upper-case extension in the build's temp folder.
    const std::string src = fixture("points.csv");
    const std::string dst = "io_test_UPPER.CSV";
    {
        std::ifstream in(src, std::ios::binary);
        std::ofstream out(dst, std::ios::binary);
        out << in.rdbuf();
    }
    CHECK(read_particles(dst).count() == 5);
    std::remove(dst.c_str());
}

TEST_CASE("broken particle files give one clear IO error naming the file", "[io][errors]") {
    require_io_error("does_not_exist.vtk", "file not found");
    require_io_error("points.xyz", "unknown particle file format");
    require_io_error("bad_truncated_points.vtk", "truncated binary data in POINTS");
    require_io_error("bad_truncated_field.vtk", "truncated binary data in FIELD array 'density'");
    require_io_error("bad_mismatch_pointdata.vtk", "mismatched array lengths");
    require_io_error("bad_mismatch_field.vtk", "mismatched array lengths");
    require_io_error("bad_header.vtk", "malformed header");
    require_io_error("bad_format.vtk", "malformed header");
    require_io_error("bad_type.vtk", "unsupported data type 'quaternion'");
    require_io_error("bad_dataset.vtk", "unsupported DATASET 'STRUCTURED_POINTS'");
    require_io_error("bad_number.vtk", "'x' is not a number");
    require_io_error("bad_ascii_short.vtk", "unexpected end of file");
    require_io_error("bad_row.csv", "mismatched array lengths");
    require_io_error("bad_value.csv", "'abc' is not a number");
    require_io_error("bad_noposition.csv", "no position columns");
    require_io_error("bad_header.csv", "malformed CSV header");
    require_io_error("bad_truncated.ply", "truncated binary data");
    require_io_error("bad_header.ply", "malformed PLY header");
}

TEST_CASE("NaN positions and h <= 0 are read, then named by validate()", "[io][errors]") {
    {
        const ParticleData d = read_particles(fixture("bad_nan.vtk"));
        REQUIRE(d.count() == 3);
        try {
            validate(d.frame());
            FAIL("validate accepted a NaN position");
        } catch (const Error& e) {
            INFO(e.what());
            CHECK(e.stage() == Stage::Input);
            CHECK(std::string(e.what()).find("'position'") != std::string::npos);
            CHECK(std::string(e.what()).find("index 1") != std::string::npos);
        }
    }
    {
        const ParticleData d = read_particles(fixture("bad_h_zero.csv"));
        try {
            validate(d.frame());
            FAIL("validate accepted h = 0");
        } catch (const Error& e) {
            INFO(e.what());
            CHECK(std::string(e.what()).find("smoothing_length") != std::string::npos);
            CHECK(std::string(e.what()).find("index 1") != std::string::npos);
        }
    }
}

TEST_CASE("empty frames read as zero particles", "[io]") {
    CHECK(read_particles(fixture("empty.vtk")).count() == 0);
    CHECK(read_particles(fixture("empty.csv")).count() == 0);
}

TEST_CASE("the CLI fixture block.vtk reads as 2016 particles", "[io][vtk]") {
    const ParticleData d = read_particles(fixture("block.vtk"));
    REQUIRE(d.count() == 2016);
    REQUIRE(d.velocity.size() == 3 * 2016);
    REQUIRE(attribute(d, "density") != nullptr);
}

// Its read time is measured by bench_io_read (bench/results/io_read.json), not asserted here.
TEST_CASE("the shared SPlisHSPlasH dam-break frame reads plausibly", "[io][vtk][shared]") {
    const std::string path = std::string(FLUIDRAY_SHARED_DATA) + "/dambreak_splishsplash_t2.00.vtk";
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) FLUIDRAY_SKIP(path << " not found");
    const ParticleData d = read_particles(path);
    REQUIRE(d.count() == 226981);
    std::size_t non_finite = 0;
    for (double x : d.position)
        non_finite += std::isfinite(x) ? 0 : 1;
    CHECK(non_finite == 0);
    REQUIRE(d.velocity.size() == 3 * 226981);
    const auto* rho = attribute(d, "density");
    const auto* id = attribute(d, "id");
    REQUIRE(rho != nullptr);
    REQUIRE(id != nullptr);
    double sum = 0.0, lo = 1e30, hi = -1e30;
    for (double r : *rho) {
        sum += r;
        lo = std::min(lo, r);
        hi = std::max(hi, r);
    }
    const double mean = sum / static_cast<double>(rho->size());
    INFO("density mean " << mean << " min " << lo << " max " << hi);
    CHECK(mean > 900.0);
    CHECK(mean < 1100.0);
    REQUIRE_NOTHROW(validate(d.frame(0.04)));
}

TEST_CASE("VTK ASCII with CRLF line ends reads like LF", "[io][vtk]") {
    const ParticleData d = read_particles(fixture("poly_ascii_crlf.vtk"));
    check_positions(d);
    check_velocity(d);
    check_h(d);
    check_kind(d);
}
