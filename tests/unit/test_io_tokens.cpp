// The readers' one tokenizer (lib/io/tokens.hpp): words, delimited fields, trimming, numbers
// and counts, with the edge cases the VTK, PLY, CSV and OBJ readers depend on; and the
// in-memory Source the fuzz targets use, read exactly like a file.
#include "fluidray/error.hpp"
#include "io/readers.hpp"
#include "io/tokens.hpp"
#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

using namespace fluidray::detail;
using Words = std::vector<std::string_view>;

TEST_CASE("split_words separates at every kind of blank and drops empty words", "[io][tokens]") {
    CHECK(split_words("").empty());
    CHECK(split_words(" \t\r\n\f\v ").empty());
    CHECK(split_words("POINTS 3 float") == Words{"POINTS", "3", "float"});
    // Runs of mixed blanks, leading and trailing (a CRLF line keeps its CR in some callers).
    CHECK(split_words("\t a \t\t b\r\n c\f\vd \r") == Words{"a", "b", "c", "d"});
    // Only blanks separate: punctuation stays in the word (OBJ "1/2/3", CSV "x,y").
    CHECK(split_words("f 1/2/3 4//6") == Words{"f", "1/2/3", "4//6"});
    // A NUL byte is not a blank (binary junk becomes a word, never a silent split).
    const std::string nul("a\0b c", 5);
    CHECK(split_words(nul) == Words{std::string_view("a\0b", 3), "c"});
    // The out-parameter form clears what was there.
    Words w{"stale"};
    split_words("x", w);
    CHECK(w == Words{"x"});
}

TEST_CASE("next_word walks a text and stops at its end", "[io][tokens]") {
    const std::string_view text = "  ab  c\n";
    std::size_t pos = 0;
    CHECK(next_word(text, pos) == "ab");
    CHECK(pos == 4);
    CHECK(next_word(text, pos) == "c");
    CHECK(next_word(text, pos).empty());
    CHECK(pos == text.size());
    CHECK(next_word(text, pos).empty()); // again at the end: still empty, pos unchanged
    CHECK(pos == text.size());
}

TEST_CASE("split_fields splits at the delimiter and trims blanks and quotes", "[io][tokens]") {
    Words f;
    split_fields("x, y ,\"z\",'h'\r", ',', f);
    CHECK(f == Words{"x", "y", "z", "h"});
    // Empty fields are kept (the CSV reader reports them by column).
    split_fields("1,,3,", ',', f);
    CHECK(f == Words{"1", "", "3", ""});
    split_fields("", ';', f);
    CHECK(f == Words{""});
    split_fields("a;b\tc", ';', f);
    CHECK(f == Words{"a", "b\tc"});
    // ' ' means runs of blanks.
    split_fields("  1 \t 2  3 ", ' ', f);
    CHECK(f == Words{"1", "2", "3"});
}

TEST_CASE("trim, lower and iequals", "[io][tokens]") {
    CHECK(trim("  \"Points:0\" \r") == "Points:0");
    CHECK(trim("'\"'").empty());
    CHECK(trim("a b") == "a b");
    CHECK(lower("POINT_Data") == "point_data");
    CHECK(iequals("Binary_Little_Endian", "binary_little_endian"));
    CHECK_FALSE(iequals("float", "float32"));
    CHECK_FALSE(iequals("", "x"));
}

TEST_CASE("parse_number accepts exactly one decimal number", "[io][tokens]") {
    double v = 0;
    CHECK(parse_number("1.5e3", v));
    CHECK(v == 1500.0);
    CHECK(parse_number("+2", v));
    CHECK(v == 2.0);
    CHECK(parse_number("-0.25", v));
    CHECK(v == -0.25);
    CHECK(parse_number("nan", v));
    CHECK(std::isnan(v));
    CHECK(parse_number("-inf", v));
    CHECK(std::isinf(v));
    for (const char* bad : {"", "+", "+-1", "1.5x", " 1", "1 ", "0x10", "1,5", "--1", "e5"}) {
        INFO("input '" << bad << "'");
        CHECK_FALSE(parse_number(bad, v));
    }
}

TEST_CASE("parse_count accepts non-negative integers up to the limit", "[io][tokens]") {
    std::size_t n = 7;
    CHECK(parse_count("0", 10, n));
    CHECK(n == 0);
    CHECK(parse_count("10", 10, n));
    CHECK(n == 10);
    for (const char* bad : {"", "11", "-1", "+1", "1.0", "3 ", "abc", "99999999999999999999999"}) {
        INFO("input '" << bad << "'");
        n = 7;
        CHECK_FALSE(parse_count(bad, 10, n));
        CHECK(n == 7); // untouched on failure
    }
}

TEST_CASE("Source::token uses the same blanks as split_words", "[io][tokens]") {
    Source s = Source::from_memory("mem.vtk", "1\t2\r\n\v3  ");
    CHECK(s.token() == "1");
    CHECK(s.token() == "2");
    CHECK(s.token() == "3");
    CHECK(s.token().empty());
    CHECK(s.at_end());
}

TEST_CASE("a reader gives the same particles from memory as from the file", "[io][tokens]") {
    for (const char* name : {"poly_binary.vtk", "points_be.ply", "points_ascii.ply", "named.csv"}) {
        INFO(name);
        const std::string path = std::string(FLUIDRAY_TEST_DATA) + "/io/" + name;
        std::ifstream in(path, std::ios::binary);
        std::ostringstream bytes;
        bytes << in.rdbuf();
        const std::string ext = std::string(name).substr(std::string(name).rfind('.'));
        Source mem = Source::from_memory("memory" + ext, bytes.str());
        const RawParticles raw = ext == ".vtk"   ? read_vtk(std::move(mem))
                                 : ext == ".ply" ? read_ply(std::move(mem))
                                                 : read_csv(std::move(mem));
        const fluidray::ParticleData file = fluidray::read_particles(path);
        CHECK(raw.position == file.position);
        CHECK(!raw.position.empty());
    }
    // Errors name the in-memory file by the name it was given.
    try {
        read_vtk(Source::from_memory("fuzz-input.vtk", "# vtk DataFile Version 2.0\n"));
        FAIL("no error");
    } catch (const fluidray::Error& e) {
        CHECK_THAT(e.what(), Catch::Contains("fuzz-input.vtk: malformed header: no title line"));
    }
}
