// Inputs the readers once mishandled (found by the fuzz targets in tests/fuzz or while writing
// their checks), read through the public readers in every build: each must now give the
// error, or the particles, named here. The fuzz build replays the same files
// (fuzz.<target>.replay).
#include "fluidray/error.hpp"
#include "fluidray/io.hpp"
#include <catch2/catch.hpp>
#include <string>

namespace {

const std::string dir = std::string(FLUIDRAY_TEST_DATA) + "/../fuzz/regressions/";

// The error message, or "read N points" / "read N triangles".
std::string outcome(const std::string& file) {
    const std::string path = dir + file;
    try {
        if (file.size() > 4 && file.compare(file.size() - 4, 4, ".obj") == 0)
            return "read " + std::to_string(fluidray::read_obj(path).indices.size() / 3) +
                   " triangles";
        return "read " + std::to_string(fluidray::read_particles(path).count()) + " points";
    } catch (const fluidray::Error& e) {
        return e.what();
    }
}

} // namespace

TEST_CASE("fuzz regressions fail with a clear error", "[io][fuzz]") {
    // file, fragment of the expected message
    const std::pair<const char*, const char*> cases[] = {
        // 1e300 is finite as a double but inf as the mesh's float: it was accepted.
        {"obj/vertex_float_overflow.obj",
         "line 1: vertex coordinate '1e300' is not a finite single-precision number"},
        // An element of 2^40 records without properties looped 2^40 times (fuzz_ply timeout).
        {"ply/element_without_properties.ply", "read 3 points"},
        // 2^32 + 1 components narrowed to int read as 1 component instead of an error.
        {"vtk/scalars_components_overflow.vtk",
         "SCALARS 'h' has 4294967297 components (1 to 4 allowed)"},
    };
    for (const auto& [file, expected] : cases) {
        INFO(file);
        CHECK_THAT(outcome(file), Catch::Contains(expected));
    }
}
