// tests/server/test_view.cpp — the parameter table: typed and command-line spellings, ranges,
// all-or-nothing requests, orbit and zoom geometry, and the "list" description.
#include "server/view.hpp"
#include <catch2/catch.hpp>

using namespace fluidray;
using namespace fluidray::server;
using nlohmann::json;

namespace {

const std::vector<std::string> kAttributes = {"speed"};

SetResult set(const json& params, const ViewState& v = {}) {
    Camera cam;
    cam.eye = {0, 0, 10};
    return apply_set(v, cam, params, kAttributes);
}

} // namespace

TEST_CASE("view: typed values and the command-line spelling give the same state", "[server]") {
    const SetResult typed = set({{"camera.eye", {1, 2, 3}}, {"width", 320}, {"mode", "ao"},
                                 {"range", {0.5, 2}}, {"quality", 40}});
    const SetResult text = set({{"camera.eye", "1,2,3"}, {"width", "320"}, {"mode", "ao"},
                                {"range", "0.5,2"}, {"quality", "40"}});
    REQUIRE(typed.error == ErrorCode::Ok);
    REQUIRE(text.error == ErrorCode::Ok);
    for (const SetResult* r : {&typed, &text}) {
        CHECK(r->view.camera.eye == Eigen::Vector3d(1, 2, 3));
        CHECK(!r->view.camera_auto);
        CHECK(r->view.width == 320);
        CHECK(r->view.mode == RenderMode::AO);
        CHECK((!r->view.auto_range && r->view.range_min == 0.5 && r->view.range_max == 2));
        CHECK(r->view.quality == 40);
    }
    // Applied in the table's order, not the request's.
    CHECK(typed.changed == std::vector<std::string>{"camera.eye", "mode", "width", "range",
                                                    "quality"});
}

TEST_CASE("view: wrong types, ranges and names are refused and change nothing", "[server]") {
    struct Case {
        json params;
        ErrorCode code;
        const char* says;
    };
    const Case cases[] = {
        {{{"width", true}}, ErrorCode::BadRequest, "width"},
        {{{"width", "abc"}}, ErrorCode::InvalidValue, "not a number"},
        {{{"width", 320.5}}, ErrorCode::InvalidValue, "integer"},
        {{{"width", 8}}, ErrorCode::InvalidValue, "not in"},
        {{{"height", 100000}}, ErrorCode::InvalidValue, "not in"},
        {{{"camera.eye", {1, 2}}}, ErrorCode::InvalidValue, "3 number"},
        {{{"camera.eye", {1, "x", 3}}}, ErrorCode::BadRequest, "numbers"},
        {{{"camera.eye", "1,nan,3"}}, ErrorCode::InvalidValue, "finite"},
        {{{"camera.up", {0, 0, 0}}}, ErrorCode::InvalidValue, "zero"},
        {{{"camera.target", {0, 0, 10}}}, ErrorCode::InvalidValue, "coincide"},
        {{{"camera.up", {0, 0, 1}}}, ErrorCode::InvalidValue, "parallel"},
        {{{"camera.fov", 0}}, ErrorCode::InvalidValue, "not in"},
        {{{"camera", "manual"}}, ErrorCode::InvalidValue, "auto"},
        {{{"mode", "wireframe"}}, ErrorCode::InvalidValue, "opaque, shadows, ao or transparent"},
        {{{"mode", 2}}, ErrorCode::BadRequest, "string"},
        {{{"color_by", "pressure"}}, ErrorCode::InvalidValue, "speed"},
        {{{"colormap", "jet"}}, ErrorCode::InvalidValue, "viridis"},
        {{{"range", {2, 1}}}, ErrorCode::InvalidValue, "min < max"},
        {{{"iso", -1}}, ErrorCode::InvalidValue, "not in"},
        {{{"encoding", "gif"}}, ErrorCode::InvalidValue, "jpeg"},
        {{{"quality", 0}}, ErrorCode::InvalidValue, "not in"},
        {{{"zoom", 0}}, ErrorCode::InvalidValue, "not in"},
        {{{"orbit", {400, 0}}}, ErrorCode::InvalidValue, "360"},
        {{{"brightness", 2}}, ErrorCode::InvalidValue, "no such parameter"},
        {json::array(), ErrorCode::BadRequest, "object"},
        {json::object(), ErrorCode::BadRequest, "object"},
        // One bad key spoils the whole request.
        {{{"width", 320}, {"mode", "nope"}}, ErrorCode::InvalidValue, "mode"},
    };
    for (const Case& c : cases) {
        INFO(c.params.dump());
        const SetResult r = set(c.params);
        CHECK(r.error == c.code);
        CHECK_THAT(r.message, Catch::Contains(c.says));
        CHECK(r.view.width == ViewState{}.width);
        CHECK(r.changed.empty());
    }
}

TEST_CASE("view: orbit keeps the distance, zoom divides it, auto starts from the frame's camera",
          "[server]") {
    // The view starts automatic: orbit starts from the newest frame's camera (eye 0,0,10).
    const SetResult r = set({{"orbit", {90, 0}}});
    REQUIRE(r.error == ErrorCode::Ok);
    CHECK(!r.view.camera_auto);
    CHECK((r.view.camera.eye - Eigen::Vector3d(10, 0, 0)).norm() < 1e-9);

    const SetResult up = set({{"orbit", {0, 30}}}, r.view);
    REQUIRE(up.error == ErrorCode::Ok);
    CHECK(up.view.camera.eye.norm() == Approx(10.0));
    CHECK(up.view.camera.eye.y() == Approx(5.0)); // 10 sin 30°

    // Elevation stops 1° short of the pole.
    const SetResult pole = set({{"orbit", {0, 180}}}, r.view);
    REQUIRE(pole.error == ErrorCode::Ok);
    CHECK(pole.view.camera.eye.normalized().y() == Approx(std::cos(M_PI / 180.0)));

    const SetResult z = set({{"zoom", 2}}, r.view);
    REQUIRE(z.error == ErrorCode::Ok);
    CHECK(z.view.camera.eye.norm() == Approx(5.0));

    const SetResult back = set({{"camera", "auto"}}, z.view);
    CHECK(back.view.camera_auto);
}

TEST_CASE("view: color_by none, range auto and the list description", "[server]") {
    SetResult r = set({{"color_by", "speed"}, {"range", {0, 3}}});
    REQUIRE(r.error == ErrorCode::Ok);
    CHECK(r.view.color_by == "speed");
    r = set({{"color_by", "none"}, {"range", "auto"}}, r.view);
    CHECK(r.view.color_by.empty());
    CHECK(r.view.auto_range);

    const json list = describe_parameters(ViewState{}, kAttributes);
    std::vector<std::string> names;
    for (const json& e : list) {
        names.push_back(e["name"]);
        CHECK(e.contains("type"));
        CHECK(e.contains("value"));
    }
    CHECK(names == std::vector<std::string>{"camera", "camera.eye", "camera.target", "camera.up",
                                            "camera.fov", "orbit", "zoom", "mode", "width",
                                            "height", "color_by", "colormap", "range", "iso",
                                            "encoding", "quality"});
    CHECK(list[7]["choices"] == json({"opaque", "shadows", "ao", "transparent"}));
    CHECK(list[8]["min"] == 16);
    CHECK(list[10]["choices"] == json({"none", "speed"}));
}
