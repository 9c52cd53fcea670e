// A reader's error quotes the offending token; a NUL or control byte in it must not cut the
// message short or reach the terminal raw (it is escaped as \xNN by fluidray::Error).
#include "fluidray/error.hpp"
#include "fluidray/io.hpp"
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <string>

using namespace fluidray;
namespace fs = std::filesystem;

TEST_CASE("io: a NUL inside a number token gives the whole message, escaped", "[io]") {
    const fs::path path = fs::temp_directory_path() / "fluidray_test_nul_token.vtk";
    {
        std::ofstream f(path, std::ios::binary);
        const std::string text = std::string("# vtk DataFile Version 3.0\nt\nASCII\n"
                                             "DATASET POLYDATA\nPOINTS 1 float\n0.0") +
                                 '\0' + "05 0 0\n";
        f.write(text.data(), static_cast<std::streamsize>(text.size()));
    }
    try {
        read_particles(path.string());
        FAIL("a NUL inside a number was accepted");
    } catch (const Error& e) {
        const std::string m = e.what();
        INFO(m);
        CHECK(m.find('\0') == std::string::npos);
        CHECK(m.find("\\x00") != std::string::npos);
        CHECK(m.find("is not a number") != std::string::npos); // the reason survives the NUL
    }
    fs::remove(path);
}
