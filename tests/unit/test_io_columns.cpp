// Grouping of table columns (PLY properties, CSV headers) into vectors by name.
#include "io/readers.hpp"
#include <catch2/catch.hpp>

using namespace fluidray::detail;

namespace {
std::vector<std::pair<std::string, std::vector<int>>>
groups(const std::vector<std::string>& names) {
    std::vector<std::pair<std::string, std::vector<int>>> out;
    for (const auto& g : group_columns(names))
        out.emplace_back(g.name, g.columns);
    return out;
}
using G = std::vector<std::pair<std::string, std::vector<int>>>;
} // namespace

TEST_CASE("x,y,z-like triples with a common prefix become vectors", "[io][columns]") {
    CHECK(groups({"x", "y", "z"}) == G{{"", {0, 1, 2}}});
    CHECK(groups({"vx", "h", "vy", "vz"}) == G{{"v", {0, 2, 3}}, {"h", {1}}});
    CHECK(groups({"Velocity_X", "Velocity_Y", "Velocity_Z"}) == G{{"Velocity", {0, 1, 2}}});
    CHECK(groups({"Points:0", "Points:1", "Points:2"}) == G{{"Points", {0, 1, 2}}});
    CHECK(groups({"f[2]", "f[0]", "f[1]"}) == G{{"f", {1, 2, 0}}});
    CHECK(groups({"pos.x", "pos.y", "pos.z"}) == G{{"pos", {0, 1, 2}}});
}

TEST_CASE("incomplete or ambiguous triples stay scalars", "[io][columns]") {
    CHECK(groups({"x", "y"}) == G{{"x", {0}}, {"y", {1}}});
    CHECK(groups({"max", "min"}) == G{{"max", {0}}, {"min", {1}}});
    CHECK(groups({"vx", "vx", "vy", "vz"}) ==
          G{{"vx", {0}}, {"vx", {1}}, {"vy", {2}}, {"vz", {3}}});
    CHECK(groups({"_0", "_1", "_2"}) == G{{"_0", {0}}, {"_1", {1}}, {"_2", {2}}});
    CHECK(groups({"a1", "a2", "a0"}) == G{{"a1", {0}}, {"a2", {1}}, {"a0", {2}}});
}
