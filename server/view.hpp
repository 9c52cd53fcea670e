// server/view.hpp — what the frames show, as clients steer it: the view state, the table of
// settable parameters (names, types, ranges) and the one validator every "set" goes through.
#pragma once
#include "fluidray/render.hpp"
#include "server/encode.hpp"
#include "server/protocol.hpp"
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace fluidray::server {

// The settings a steering client changes. The engine renders a frame from it; the server
// encodes the frame with `encoding` and `quality`.
struct ViewState {
    Camera camera;            // used when camera_auto is false
    bool camera_auto = true;  // the engine frames the fluid (Camera::frame)
    // Vertical field of view of the automatic camera, degrees: the configured one. Steering
    // camera.fov changes only the explicit camera, so "camera=auto" goes back to this framing.
    double auto_fov_deg = 45.0;
    RenderMode mode = RenderMode::Opaque;
    int width = 960, height = 540;     // pixels
    std::string color_by;              // attribute name; empty = no colour mapping
    Colormap colormap = Colormap::Viridis;
    bool auto_range = true;            // range from the attribute's min/max
    double range_min = 0.0, range_max = 1.0;
    double iso = 0.2;                  // iso value of the surface field
    Encoding encoding = Encoding::Jpeg;
    int quality = 80;                  // JPEG quality, 1..100
};

// Result of validating one "set" request against the parameter table: all or nothing.
struct SetResult {
    ErrorCode error = ErrorCode::Ok;
    std::string message;             // names the offending key when error != Ok
    ViewState view;                  // the new state (the old one when error != Ok)
    std::vector<std::string> changed; // keys of `params` that were applied, in applied order
};

// Applies `params` (a JSON object of key -> value, keys as in docs/PROTOCOL.md) to `current`.
// Values may be typed JSON or the command-line spelling as a string ("1,2,3", "320"), so clients
// need no table of their own. Keys apply in a fixed order (camera, camera.*, orbit, zoom, then
// the rest). `attributes` are the names color_by may take. `current_camera` is the camera of the
// newest frame, which orbit and zoom start from when the camera is automatic.
SetResult apply_set(const ViewState& current, const Camera& current_camera,
                    const nlohmann::json& params, const std::vector<std::string>& attributes);

// The parameter table with current values, for the "list" reply: [{name, type, ...}].
nlohmann::json describe_parameters(const ViewState& view, const std::vector<std::string>& attributes);

// {"eye":[x,y,z],"target":[...],"up":[...],"fov":deg}
nlohmann::json camera_json(const Camera& camera);

} // namespace fluidray::server
