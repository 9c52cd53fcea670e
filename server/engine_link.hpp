// server/engine_link.hpp — the seam between the frame server and the in-situ engine
// (fluidray/insitu.hpp): a SteeringTarget that records what clients asked for, hands the
// engine's driver the view to render next, and turns every frame the engine publishes into a
// server Frame. Neither side learns the other's internals.
#pragma once
#include "fluidray/insitu.hpp"
#include "server/frame_server.hpp"
#include <mutex>

namespace fluidray::server {

// The engine's view settings for a server view state. iso and encoding have no place there:
// the iso value is a preprocessing setting (it applies from the next solver step) and the
// encoding is the server's.
ViewSettings to_engine_view(const ViewState& view);

class EngineLink : public SteeringTarget {
  public:
    // `initial` is the server's initial view (ServerConfig::view).
    explicit EngineLink(const ViewState& initial);
    // Where published frames go; set before the engine publishes (null: frames are dropped).
    void attach(FrameServer* server);

    // SteeringTarget, called on the server thread.
    Reply apply(const Request& request) override;
    std::vector<std::string> attributes() override;
    nlohmann::json stats() override;

    // The engine's side, on the thread that drives InSituEngine.
    struct Next {
        ViewSettings view; // for EngineSettings::view or InSituEngine::render_again
        ViewState state;   // the whole steered state (iso, encoding...)
        uint64_t view_seq = 0;
        bool changed = false; // differs from the view last handed out: a re-render is due
        bool paused = false;  // pause_view: render and publish nothing
    };
    // The view to render next; frames published from now on are tagged with it.
    Next next_view();
    // Names color_by may take (the model's attribute); the server's "list" shows them.
    void set_attributes(std::vector<std::string> names);
    // For InSituEngine::set_sink: copies the image into a Frame tagged with the view of the
    // last next_view(), with the timings and the camera used from the frame's stats.
    FrameSink sink();

  private:
    void publish(const PublishedFrame& frame);

    std::mutex mutex_;
    FrameServer* server_ = nullptr;
    ViewState requested_;       // newest accepted by the server
    uint64_t requested_seq_ = 0;
    ViewState rendering_;       // handed out by next_view()
    uint64_t rendering_seq_ = 0;
    bool handed_out_ = false;
    bool paused_ = false;
    bool depth_wanted_ = false; // a snapshot is pending: send depth with the next frame
    std::vector<std::string> attributes_;
    uint64_t frames_ = 0, rerenders_ = 0;
};

} // namespace fluidray::server
