// Robustness of the particle readers: every truncation and seeded random corruptions of the
// fixtures either read consistently or throw fluidray::Error — never another exception, a
// crash or an out-of-bounds read (run under ASan by scripts/test).
#include "fluidray/error.hpp"
#include "fluidray/io.hpp"
#include <catch2/catch.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <unistd.h>

using namespace fluidray;

namespace {

std::string slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

// Probe files go to memory when the system has a tmpfs: thousands of them are written.
std::string probe_path(const std::string& ext) {
    std::error_code ec;
    const bool shm = std::filesystem::is_directory("/dev/shm", ec);
    return (shm ? std::string("/dev/shm/") : std::string()) + "fluidray_io_probe_" +
           std::to_string(::getpid()) + ext;
}

// Reads `bytes` as a file with extension `ext`; returns false on a clean fluidray::Error.
bool try_read(const std::string& bytes, const std::string& ext, std::string& what) {
    const std::string path = probe_path(ext);
    {
        std::ofstream out(path, std::ios::binary | std::ios::trunc);
        out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    }
    try {
        const ParticleData d = read_particles(path);
        // Whatever was read must be self-consistent.
        REQUIRE(d.position.size() == 3 * d.count());
        REQUIRE((d.velocity.empty() || d.velocity.size() == 3 * d.count()));
        REQUIRE((d.smoothing_length.empty() || d.smoothing_length.size() == d.count()));
        REQUIRE((d.kind.empty() || d.kind.size() == d.count()));
        REQUIRE(d.attributes.size() == d.attribute_names.size());
        for (const auto& a : d.attributes)
            REQUIRE(a.size() == d.count());
        return true;
    } catch (const Error& e) {
        what = e.what();
        REQUIRE(e.stage() == Stage::IO);
        REQUIRE(what.find('\n') == std::string::npos);
        return false;
    }
}

} // namespace

TEST_CASE("truncated and corrupted particle files read consistently or fail cleanly",
          "[io][errors]") {
    const char* fixtures[] = {"poly_ascii.vtk",   "poly_binary.vtk",      "ugrid_ascii.vtk",
                              "ugrid_binary.vtk", "ugrid_v51_binary.vtk", "ugrid_v51_ascii.vtk",
                              "types_binary.vtk", "points_ascii.ply",     "points_le.ply",
                              "points_be.ply",    "points.csv",           "paraview.csv"};
    const uint32_t seed = 20261213;
    std::mt19937 rng(seed);
    for (const char* name : fixtures) {
        const std::string full = slurp(std::string(FLUIDRAY_TEST_DATA) + "/io/" + name);
        const std::string ext = std::string(name).substr(std::string(name).find_last_of('.'));
        REQUIRE(full.size() > 0);
        std::size_t failures = 0;
        std::string what;
        // Every truncation of a binary file must fail (the data ends early); ASCII ones may
        // happen to stop at a record boundary.
        // Every length through the header, every other one in the data.
        for (std::size_t len = 0; len < full.size(); len += (len < 200 ? 1 : 2)) {
            INFO(name << " truncated to " << len << " bytes");
            if (!try_read(full.substr(0, len), ext, what)) ++failures;
        }
        CHECK(failures > 0);
        // Random byte corruptions (1 to 4 bytes) anywhere in the file.
        for (int k = 0; k < 100; ++k) {
            std::string bad = full;
            const int flips = 1 + static_cast<int>(rng() % 4);
            for (int f = 0; f < flips; ++f)
                bad[rng() % bad.size()] = static_cast<char>(rng() & 0xff);
            INFO(name << " corruption " << k << " (seed " << seed << ")");
            try_read(bad, ext, what);
        }
    }
    for (const char* ext : {".vtk", ".ply", ".csv"})
        std::remove(probe_path(ext).c_str());
}

TEST_CASE("huge announced counts fail without allocating", "[io][errors]") {
    std::string what;
    const std::string vtk =
        "# vtk DataFile Version 3.0\nt\nBINARY\nDATASET POLYDATA\nPOINTS 999999999999 float\n";
    CHECK_FALSE(try_read(vtk, ".vtk", what));
    CHECK(what.find("truncated") != std::string::npos);
    const std::string ply = "ply\nformat binary_little_endian 1.0\nelement vertex 999999999999\n"
                            "property float x\nproperty float y\nproperty float z\nend_header\n";
    CHECK_FALSE(try_read(ply, ".ply", what));
    CHECK(what.find("truncated") != std::string::npos);
    const std::string field =
        "# vtk DataFile Version 3.0\nt\nBINARY\nDATASET POLYDATA\nPOINTS 1 float\n"
        "\0\0\0\0\0\0\0\0\0\0\0\0\nPOINT_DATA 1\nFIELD f 1\nbig 1000000 1 float\n";
    CHECK_FALSE(try_read(field, ".vtk", what));
    for (const char* ext : {".vtk", ".ply"})
        std::remove(probe_path(ext).c_str());
}
