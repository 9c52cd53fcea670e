// Robustness of the particle readers, case by case: every truncation of every fixture and
// seeded random corruptions either fail with one clean IO error naming the file, or read data
// that is consistent (a truncation: the full file's data, cut short only where a text file
// ends early) and then validates or is rejected by validate() with a clean error. Never another
// exception, a crash or an out-of-bounds read (the suite also runs under ASan).
#include "fluidray/error.hpp"
#include "fluidray/io.hpp"
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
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

struct Outcome {
    bool read = false;
    ParticleData data;
    std::string what; // the error message when !read
};

// Reads `bytes` as a file with extension `ext`. A failure must be one clean fluidray::Error of
// the IO stage: one line "io: <file>: <reason>".
Outcome try_read(const std::string& bytes, const std::string& ext) {
    const std::string path = probe_path(ext);
    {
        std::ofstream out(path, std::ios::binary | std::ios::trunc);
        out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    }
    Outcome o;
    try {
        o.data = read_particles(path);
        o.read = true;
    } catch (const Error& e) {
        o.what = e.what();
        INFO("error: " << o.what);
        CHECK(e.stage() == Stage::IO);
        CHECK(o.what.find('\n') == std::string::npos);
        const std::string prefix = "io: " + path + ": ";
        CHECK(o.what.rfind(prefix, 0) == 0);
        // A reason follows. (Not checked longer: a token quoted from a corrupted file is copied
        // raw, and a NUL byte in it ends what() inside the quote; reported to lib/io.)
        CHECK(o.what.size() > prefix.size());
    }
    return o;
}

// Whatever was read is self-consistent: every array has one entry (or 3) per particle.
void require_consistent(const ParticleData& d) {
    REQUIRE(d.position.size() == 3 * d.count());
    REQUIRE((d.velocity.empty() || d.velocity.size() == 3 * d.count()));
    REQUIRE((d.smoothing_length.empty() || d.smoothing_length.size() == d.count()));
    REQUIRE((d.kind.empty() || d.kind.size() == d.count()));
    REQUIRE(d.attributes.size() == d.attribute_names.size());
    for (const auto& a : d.attributes)
        REQUIRE(a.size() == d.count());
}

// The arrays of a read by name: the special ones and every attribute.
std::map<std::string, std::vector<double>> arrays(const ParticleData& d) {
    std::map<std::string, std::vector<double>> m;
    m["@position"] = d.position;
    if (!d.velocity.empty()) m["@velocity"] = d.velocity;
    if (!d.smoothing_length.empty()) m["@h"] = d.smoothing_length;
    if (!d.kind.empty()) m["@kind"] = std::vector<double>(d.kind.begin(), d.kind.end());
    for (std::size_t a = 0; a < d.attributes.size(); ++a)
        m[d.attribute_names[a]] = d.attributes[a];
    return m;
}

// A successful read of a truncated file holds the full file's data: the same particles (CSV:
// the first rows, it announces no count), every array it has equal to the full file's, bit
// for bit; in a text file only the values of its last particle may differ (the last number
// cut short). Arrays the full file does not have appear only in a header cut short before
// any row (CSV: "x,y,z,vx" groups differently from "x,y,z,vx,vy,vz").
void require_prefix_of(const ParticleData& cut, const ParticleData& full, bool text, bool csv) {
    require_consistent(cut);
    if (csv)
        REQUIRE(cut.count() <= full.count());
    else
        REQUIRE(cut.count() == full.count());
    const auto want = arrays(full);
    for (const auto& [name, values] : arrays(cut)) {
        INFO("array " << name);
        const auto it = want.find(name);
        if (it == want.end()) {
            REQUIRE(cut.count() == 0);
            continue;
        }
        const std::size_t stride = cut.count() ? values.size() / cut.count() : 1;
        const std::size_t exact = text && cut.count() ? values.size() - stride : values.size();
        for (std::size_t k = 0; k < exact; ++k) {
            INFO("value " << k);
            REQUIRE((values[k] == it->second[k] ||
                     (std::isnan(values[k]) && std::isnan(it->second[k]))));
        }
    }
}

struct Fixture {
    const char* name;
    bool text;
    // Truncations that read as a valid shorter file, measured: cuts at a section or row end,
    // inside the last number of a section or row, inside skipped cell data or METADATA, and
    // (CSV) inside the header before any row. A reader that accepts more cuts fails here.
    std::size_t max_reads;
};

const Fixture fixtures[] = {
    {"poly_ascii.vtk", true, 43},        {"poly_binary.vtk", false, 18},
    {"ugrid_ascii.vtk", true, 27},       {"ugrid_binary.vtk", false, 13},
    {"ugrid_v51_binary.vtk", false, 11}, {"ugrid_v51_ascii.vtk", true, 38},
    {"types_binary.vtk", false, 5},      {"points_ascii.ply", true, 1},
    {"points_le.ply", false, 0},         {"points_be.ply", false, 0},
    {"points.csv", true, 38},            {"paraview.csv", true, 79}};

std::string extension(const std::string& name) {
    return name.substr(name.find_last_of('.'));
}

void remove_probes() {
    for (const char* ext : {".vtk", ".ply", ".csv"})
        std::remove(probe_path(ext).c_str());
}

} // namespace

TEST_CASE("every truncation of every fixture fails cleanly or reads a prefix of the file",
          "[io][errors]") {
    for (const Fixture& f : fixtures) {
        const std::string full = slurp(std::string(FLUIDRAY_TEST_DATA) + "/io/" + f.name);
        const std::string ext = extension(f.name);
        const bool csv = ext == ".csv", ply = ext == ".ply";
        REQUIRE(full.size() > 0);
        const Outcome whole = try_read(full, ext);
        REQUIRE(whole.read);
        REQUIRE(whole.data.count() == 5);
        std::size_t failed = 0, read = 0;
        for (std::size_t len = 0; len < full.size(); ++len) {
            INFO(f.name << " truncated to " << len << " of " << full.size() << " bytes");
            const Outcome o = try_read(full.substr(0, len), ext);
            if (!o.read) {
                ++failed;
                continue;
            }
            ++read;
            require_prefix_of(o.data, whole.data, f.text, csv);
            // A binary PLY announces its record count and has nothing after the records: every
            // cut is detected. An ASCII PLY reads only with its last line end cut.
            if (ply) REQUIRE((f.text && len + 1 == full.size()));
        }
        INFO(f.name << ": " << failed << " truncations failed, " << read
                    << " read as a valid shorter file");
        CHECK(read <= f.max_reads);
        CHECK(failed + read == full.size());
    }
    remove_probes();
}

TEST_CASE("every seeded corruption fails cleanly or reads a frame validate() decides",
          "[io][errors]") {
    const uint32_t seed = 20261213;
    INFO("seed " << seed);
    std::mt19937 rng(seed);
    for (const Fixture& f : fixtures) {
        const std::string full = slurp(std::string(FLUIDRAY_TEST_DATA) + "/io/" + f.name);
        const std::string ext = extension(f.name);
        std::size_t io_errors = 0, valid = 0, rejected = 0;
        // Random byte corruptions (1 to 4 bytes) anywhere in the file.
        for (int k = 0; k < 100; ++k) {
            std::string bad = full;
            const int flips = 1 + static_cast<int>(rng() % 4);
            for (int i = 0; i < flips; ++i)
                bad[rng() % bad.size()] = static_cast<char>(rng() & 0xff);
            INFO(f.name << " corruption " << k);
            const Outcome o = try_read(bad, ext);
            if (!o.read) {
                ++io_errors;
                continue;
            }
            // Read: consistent arrays, then validate() either accepts the frame or names the
            // bad value (a flipped byte can make a NaN, a negative h or an unknown kind).
            require_consistent(o.data);
            try {
                validate(o.data.frame(0.04));
                ++valid;
            } catch (const Error& e) {
                INFO("validate: " << e.what());
                CHECK(e.stage() == Stage::Input);
                CHECK(std::string(e.what()).find('\'') != std::string::npos); // names an array
                ++rejected;
            }
        }
        // Each case is one of the three (asserted above). Measured with this seed: text files
        // 90-97 IO errors and 3-10 valid frames (a digit replaced by a digit); binary files
        // 53-67 IO errors, 31-45 valid frames, 0-7 rejected by validate() (NaN, h <= 0, kind).
        INFO(f.name << ": " << io_errors << " IO errors, " << valid << " valid frames, "
                    << rejected << " rejected by validate()");
        CHECK(io_errors + valid + rejected == 100);
    }
    remove_probes();
}

TEST_CASE("huge announced counts fail without allocating", "[io][errors]") {
    const std::string vtk =
        "# vtk DataFile Version 3.0\nt\nBINARY\nDATASET POLYDATA\nPOINTS 999999999999 float\n";
    Outcome o = try_read(vtk, ".vtk");
    CHECK_FALSE(o.read);
    CHECK(o.what.find("truncated") != std::string::npos);
    const std::string ply = "ply\nformat binary_little_endian 1.0\nelement vertex 999999999999\n"
                            "property float x\nproperty float y\nproperty float z\nend_header\n";
    o = try_read(ply, ".ply");
    CHECK_FALSE(o.read);
    CHECK(o.what.find("truncated") != std::string::npos);
    const std::string field =
        std::string("# vtk DataFile Version 3.0\nt\nBINARY\nDATASET POLYDATA\nPOINTS 1 float\n") +
        std::string(12, '\0') + "\nPOINT_DATA 1\nFIELD f 1\nbig 1000000 1 float\n";
    o = try_read(field, ".vtk");
    CHECK_FALSE(o.read);
    CHECK(o.what.find("FIELD array 'big' has 1000000 components") != std::string::npos);
    remove_probes();
}
