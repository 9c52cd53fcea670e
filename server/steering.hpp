// server/steering.hpp — the seam between the frame server and whatever renders: the requests
// the server has validated and hands on, the interface the in-situ engine implements, the
// frames it publishes back, and the commands queued for the solver.
#pragma once
#include "server/view.hpp"
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace fluidray::server {

// A validated steering request the server cannot answer alone.
struct Request {
    enum class Kind : int {
        Set = 0,         // `view` is the new view state; `changed` names the keys applied
        PauseView = 1,   // stop rendering and publishing until ResumeView
        ResumeView = 2,
        Snapshot = 3,    // the engine may write a lossless image and depth; the server also
                         // sends the requester the first frame that reflects view_seq, as PNG
    };
    Kind kind = Kind::Set;
    uint64_t view_seq = 0; // server-wide steering sequence number of this request
    ViewState view;        // the view state after this request
    std::vector<std::string> changed;
};

// What the target answers; `data` is merged into the reply sent to the client.
struct Reply {
    ErrorCode error = ErrorCode::Ok;
    std::string message;
    nlohmann::json data = nlohmann::json::object();
};

// Implemented by the renderer (the in-situ engine; a fake one in tests). Every call comes from
// the server thread and must return quickly: apply() records the request and lets the
// renderer's own thread act on it; the frame that reflects it is published later with
// Frame::view_seq >= Request::view_seq.
class SteeringTarget {
  public:
    virtual ~SteeringTarget() = default;
    virtual Reply apply(const Request& request) = 0;
    // Names of the attributes color_by may take (the newest model's).
    virtual std::vector<std::string> attributes() = 0;
    // Renderer figures merged into the "stats" reply under "engine".
    virtual nlohmann::json stats() { return nlohmann::json::object(); }
};

// One rendered frame as the renderer publishes it. Pixels are moved in, never copied.
struct Frame {
    int width = 0, height = 0;
    std::vector<uint8_t> rgba;  // 4 * width * height, row 0 at the top
    std::vector<float> depth;   // optional: width * height ray distances, sent with snapshots
    uint64_t step = 0;          // solver step the model came from
    double time = 0.0;          // solver time of that step
    uint64_t view_seq = 0;      // the last steering request reflected in this frame
    ViewState view;             // the view it was rendered with (camera = the camera used)
    double preprocess_s = 0.0;  // wall time of the preprocessing that built the model (0 when
                                // the frame re-renders a cached model)
    double render_s = 0.0;
    double blocked_s = -1.0;    // the solver's wait in its call (< 0: a re-render, no call)
    bool reduced = false;       // a fast reduced-size frame after a view change; the full follows
};

// A command for the solver, queued until the solver asks (FrameServer::next_solver_command).
struct SolverCommand {
    enum class Kind : int { Pause = 0, Resume = 1, Stop = 2, Set = 3 };
    Kind kind = Kind::Pause;
    std::string name; // Set: the parameter
    double value = 0.0;
    uint64_t seq = 0; // server-wide order of solver commands
};

// A named numeric parameter the solver accepts through SolverCommand::Set.
struct SolverParameter {
    std::string name;
    double min = 0.0, max = 0.0, value = 0.0; // value: the solver's current one
    std::string description;
};

} // namespace fluidray::server
