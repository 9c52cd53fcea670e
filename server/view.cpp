// server/view.cpp — the parameter table: one entry per settable key with its type, range and
// how it changes a ViewState; validation and the "list" description both read it.
#include "server/view.hpp"
#include "fluidray/names.hpp"
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <sstream>

namespace fluidray::server {

namespace {

using nlohmann::json;
using Vec3 = Eigen::Vector3d;


// Why a value was refused; thrown inside the table, turned into a reply by apply_set.
struct Refusal {
    ErrorCode code;
    std::string message;
};

[[noreturn]] void refuse(ErrorCode code, const std::string& key, const std::string& why) {
    throw Refusal{code, key + ": " + why};
}

// Numbers from JSON numbers or from the command-line spelling "a,b,c".
std::vector<double> numbers(const std::string& key, const json& v, std::size_t n) {
    std::vector<double> out;
    if (v.is_number()) {
        out.push_back(v.get<double>());
    } else if (v.is_array()) {
        for (const json& e : v) {
            if (!e.is_number()) refuse(ErrorCode::BadRequest, key, "array elements must be numbers");
            out.push_back(e.get<double>());
        }
    } else if (v.is_string()) {
        std::stringstream ss(v.get<std::string>());
        std::string item;
        while (std::getline(ss, item, ',')) {
            char* end = nullptr;
            const double d = std::strtod(item.c_str(), &end);
            if (item.empty() || end == item.c_str() || *end != '\0')
                refuse(ErrorCode::InvalidValue, key, "'" + item + "' is not a number");
            out.push_back(d);
        }
    } else {
        refuse(ErrorCode::BadRequest, key, "expects " + std::to_string(n) + " number(s)");
    }
    if (out.size() != n)
        refuse(ErrorCode::InvalidValue, key, "expects " + std::to_string(n) + " number(s)");
    for (double d : out)
        if (!std::isfinite(d)) refuse(ErrorCode::InvalidValue, key, "numbers must be finite");
    return out;
}

double number_in(const std::string& key, const json& v, double lo, double hi) {
    const double d = numbers(key, v, 1)[0];
    if (d < lo || d > hi) {
        std::ostringstream m;
        m << d << " is not in [" << lo << ", " << hi << "]";
        refuse(ErrorCode::InvalidValue, key, m.str());
    }
    return d;
}

int int_in(const std::string& key, const json& v, int lo, int hi) {
    const double d = number_in(key, v, lo, hi);
    if (d != std::floor(d)) refuse(ErrorCode::InvalidValue, key, "expects an integer");
    return static_cast<int>(d);
}

std::string word(const std::string& key, const json& v) {
    if (!v.is_string()) refuse(ErrorCode::BadRequest, key, "expects a string");
    return v.get<std::string>();
}

Vec3 vec3(const std::string& key, const json& v) {
    const auto n = numbers(key, v, 3);
    return {n[0], n[1], n[2]};
}

// A value of an enum of the C++ API by its name (fluidray/names.hpp: any case, aliases too).
template <class E> E choice(const std::string& key, const json& v) {
    const std::string w = word(key, v);
    E e{};
    if (!parse_name(w, e)) refuse(ErrorCode::InvalidValue, key, "'" + w + "' is not " + name_list<E>());
    return e;
}

// Rotates the eye about the target: azimuth about `up`, then elevation towards it, kept 1°
// away from the poles so that the view never flips over.
void orbit(Camera& c, double azimuth_deg, double elevation_deg) {
    const double rad = M_PI / 180.0;
    const Vec3 up = c.up.normalized();
    Vec3 offset = c.eye - c.target;
    offset = Eigen::AngleAxisd(azimuth_deg * rad, up) * offset;
    const double polar = std::acos(std::clamp(offset.normalized().dot(up), -1.0, 1.0));
    const double target_polar = std::clamp(polar - elevation_deg * rad, rad, M_PI - rad);
    const Vec3 right = offset.cross(up); // rotating about it lifts the eye
    if (right.norm() > 1e-12)
        offset = Eigen::AngleAxisd(polar - target_polar, right.normalized()) * offset;
    c.eye = c.target + offset;
}

struct Param {
    const char* name;
    // Changes the state (throws Refusal); the list entry with the current value.
    std::function<void(ViewState&, const json&, const std::vector<std::string>&)> apply;
    std::function<json(const ViewState&, const std::vector<std::string>&)> describe;
};

// Makes the camera explicit (starting from the newest frame's when it was automatic).
Camera& explicit_camera(ViewState& v, const Camera& current) {
    if (v.camera_auto) v.camera = current;
    v.camera_auto = false;
    return v.camera;
}

json range_entry(double lo, double hi) { return {{"min", lo}, {"max", hi}}; }

json entry(const char* type, json value, json extra = json::object()) {
    json e = {{"type", type}, {"value", std::move(value)}};
    e.update(extra);
    return e;
}

// The table, in the order keys are applied. Camera entries need the newest frame's camera.
std::vector<Param> table(const Camera& current) {
    return {
        {"camera",
         [](ViewState& v, const json& j, const auto&) {
             if (word("camera", j) != "auto")
                 refuse(ErrorCode::InvalidValue, "camera", "the only value is 'auto'");
             v.camera_auto = true;
         },
         [](const ViewState& v, const auto&) {
             return entry("enum", v.camera_auto ? "auto" : "explicit",
                          {{"choices", {"auto"}}});
         }},
        {"camera.eye",
         [current](ViewState& v, const json& j, const auto&) {
             explicit_camera(v, current).eye = vec3("camera.eye", j);
         },
         [](const ViewState& v, const auto&) {
             return entry("vec3", camera_json(v.camera)["eye"]);
         }},
        {"camera.target",
         [current](ViewState& v, const json& j, const auto&) {
             explicit_camera(v, current).target = vec3("camera.target", j);
         },
         [](const ViewState& v, const auto&) {
             return entry("vec3", camera_json(v.camera)["target"]);
         }},
        {"camera.up",
         [current](ViewState& v, const json& j, const auto&) {
             const Vec3 up = vec3("camera.up", j);
             if (up.norm() == 0.0) refuse(ErrorCode::InvalidValue, "camera.up", "is zero");
             explicit_camera(v, current).up = up;
         },
         [](const ViewState& v, const auto&) {
             return entry("vec3", camera_json(v.camera)["up"]);
         }},
        {"camera.fov",
         [current](ViewState& v, const json& j, const auto&) {
             explicit_camera(v, current).fov_deg = number_in("camera.fov", j, 1.0, 179.0);
         },
         [](const ViewState& v, const auto&) {
             return entry("number", v.camera.fov_deg, range_entry(1.0, 179.0));
         }},
        {"orbit",
         [current](ViewState& v, const json& j, const auto&) {
             const auto d = numbers("orbit", j, 2);
             if (std::abs(d[0]) > 360.0 || std::abs(d[1]) > 180.0)
                 refuse(ErrorCode::InvalidValue, "orbit",
                        "azimuth must be within ±360° and elevation within ±180°");
             orbit(explicit_camera(v, current), d[0], d[1]);
         },
         [](const ViewState&, const auto&) {
             return entry("vec2", {0.0, 0.0},
                          {{"delta", true}, {"min", -360.0}, {"max", 360.0},
                           {"unit", "degrees (azimuth, elevation)"}});
         }},
        {"zoom",
         [current](ViewState& v, const json& j, const auto&) {
             const double f = number_in("zoom", j, 0.01, 100.0);
             Camera& c = explicit_camera(v, current);
             c.eye = c.target + (c.eye - c.target) / f;
         },
         [](const ViewState&, const auto&) {
             return entry("number", 1.0,
                          {{"delta", true}, {"min", 0.01}, {"max", 100.0},
                           {"unit", "factor: the eye's distance to the target is divided by it"}});
         }},
        {"mode",
         [](ViewState& v, const json& j, const auto&) {
             v.mode = choice<RenderMode>("mode", j);
         },
         [](const ViewState& v, const auto&) {
             return entry("enum", name_of(v.mode), {{"choices", names_of<RenderMode>()}});
         }},
        {"width",
         [](ViewState& v, const json& j, const auto&) { v.width = int_in("width", j, 16, 7680); },
         [](const ViewState& v, const auto&) {
             return entry("int", v.width, range_entry(16, 7680));
         }},
        {"height",
         [](ViewState& v, const json& j, const auto&) {
             v.height = int_in("height", j, 16, 4320);
         },
         [](const ViewState& v, const auto&) {
             return entry("int", v.height, range_entry(16, 4320));
         }},
        {"color_by",
         [](ViewState& v, const json& j, const std::vector<std::string>& attributes) {
             const std::string w = word("color_by", j);
             if (w.empty() || w == "none") {
                 v.color_by.clear();
                 return;
             }
             for (const auto& a : attributes)
                 if (a == w) {
                     v.color_by = w;
                     return;
                 }
             std::string list = "none";
             for (const auto& a : attributes) list += ", " + a;
             refuse(ErrorCode::InvalidValue, "color_by",
                    "no attribute '" + w + "' (there are: " + list + ")");
         },
         [](const ViewState& v, const std::vector<std::string>& attributes) {
             json c = json::array({"none"});
             for (const auto& a : attributes) c.push_back(a);
             return entry("enum", v.color_by.empty() ? "none" : v.color_by, {{"choices", c}});
         }},
        {"colormap",
         [](ViewState& v, const json& j, const auto&) {
             v.colormap = choice<Colormap>("colormap", j);
         },
         [](const ViewState& v, const auto&) {
             return entry("enum", name_of(v.colormap), {{"choices", names_of<Colormap>()}});
         }},
        {"range",
         [](ViewState& v, const json& j, const auto&) {
             if (j.is_string() && j.get<std::string>() == "auto") {
                 v.auto_range = true;
                 return;
             }
             const auto r = numbers("range", j, 2);
             if (!(r[0] < r[1])) refuse(ErrorCode::InvalidValue, "range", "needs min < max");
             v.auto_range = false;
             v.range_min = r[0];
             v.range_max = r[1];
         },
         [](const ViewState& v, const auto&) {
             return entry("range",
                          v.auto_range ? json("auto") : json({v.range_min, v.range_max}));
         }},
        {"iso",
         [](ViewState& v, const json& j, const auto&) { v.iso = number_in("iso", j, 1e-3, 1.0); },
         [](const ViewState& v, const auto&) {
             return entry("number", v.iso, range_entry(1e-3, 1.0));
         }},
        {"encoding",
         [](ViewState& v, const json& j, const auto&) {
             const std::string w = word("encoding", j);
             const auto e = parse_encoding(w);
             if (!e) refuse(ErrorCode::InvalidValue, "encoding", "'" + w + "' is not jpeg, png or raw");
             v.encoding = *e;
         },
         [](const ViewState& v, const auto&) {
             return entry("enum", encoding_name(v.encoding),
                          {{"choices", {"jpeg", "png", "raw"}}});
         }},
        {"quality",
         [](ViewState& v, const json& j, const auto&) {
             v.quality = int_in("quality", j, 1, 100);
         },
         [](const ViewState& v, const auto&) {
             return entry("int", v.quality, range_entry(1, 100));
         }},
    };
}

} // namespace

json camera_json(const Camera& c) {
    return {{"eye", {c.eye.x(), c.eye.y(), c.eye.z()}},
            {"target", {c.target.x(), c.target.y(), c.target.z()}},
            {"up", {c.up.x(), c.up.y(), c.up.z()}},
            {"fov", c.fov_deg}};
}

SetResult apply_set(const ViewState& current, const Camera& current_camera, const json& params,
                    const std::vector<std::string>& attributes) {
    SetResult result;
    result.view = current;
    if (!params.is_object() || params.empty()) {
        result.error = ErrorCode::BadRequest;
        result.message = "params: expects a non-empty object of key -> value";
        return result;
    }
    const std::vector<Param> params_table = table(current_camera);
    for (auto it = params.begin(); it != params.end(); ++it) {
        bool known = false;
        for (const Param& p : params_table) known = known || it.key() == p.name;
        if (!known) {
            result.error = ErrorCode::InvalidValue;
            result.message = it.key() + ": no such parameter (the list request names them)";
            return result;
        }
    }
    ViewState next = current;
    try {
        for (const Param& p : params_table) {
            auto it = params.find(p.name);
            if (it == params.end()) continue;
            p.apply(next, *it, attributes);
            result.changed.push_back(p.name);
        }
        if (!next.camera_auto) {
            const Vec3 view = next.camera.target - next.camera.eye;
            if (view.norm() == 0.0)
                refuse(ErrorCode::InvalidValue, "camera", "eye and target coincide");
            if (view.normalized().cross(next.camera.up.normalized()).norm() < 1e-6)
                refuse(ErrorCode::InvalidValue, "camera", "up is parallel to the view direction");
        }
    } catch (const Refusal& r) {
        result.error = r.code;
        result.message = r.message;
        result.changed.clear();
        return result;
    }
    result.view = next;
    return result;
}

json describe_parameters(const ViewState& view, const std::vector<std::string>& attributes) {
    json out = json::array();
    for (const Param& p : table(view.camera)) {
        json e = p.describe(view, attributes);
        e["name"] = p.name;
        out.push_back(e);
    }
    return out;
}

} // namespace fluidray::server
