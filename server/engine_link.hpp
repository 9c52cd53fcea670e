// server/engine_link.hpp — the seam between the frame server and the in-situ engine
// (fluidray/insitu.hpp): the server's SteeringTarget and the engine's LiveView. It records
// what clients asked for, hands the engine the view of each frame and of each re-render, and
// turns every frame the engine publishes into a server Frame. Neither side learns the other's
// internals.
#pragma once
#include "fluidray/insitu.hpp"
#include "server/frame_server.hpp"
#include <condition_variable>
#include <deque>
#include <mutex>
#include <optional>

namespace fluidray::server {

// The engine's view settings for a server view state. iso and encoding have no place there:
// the iso value is a preprocessing setting (EngineSettings::iso, from the next solver step)
// and the encoding is the server's.
ViewSettings to_engine_view(const ViewState& view);

class EngineLink : public SteeringTarget, public LiveView {
  public:
    // `initial` is the server's initial view (ServerConfig::view). Snapshots are also written
    // into snapshot_dir ("" = returned to the client only): snapshot_<step>_<view_seq>.png
    // and the depth as .exr.
    explicit EngineLink(const ViewState& initial, std::string snapshot_dir = "");
    // Where published frames go; set before the engine publishes (null: frames are dropped).
    void attach(FrameServer* server);

    // SteeringTarget, called on the server thread.
    Reply apply(const Request& request) override;
    std::vector<std::string> attributes() override;
    nlohmann::json stats() override;

    // LiveView, called by the engine. Until a client has steered, frames follow the solver's
    // configured view; from then on the steered one.
    Choice frame_view(const ViewSettings& configured, double iso) override;
    Choice wait_rerender(double timeout_s) override;
    bool rerender_due() override;
    void stop() override;
    // A frame rendered with an older view than one already re-rendered is not shown (it would
    // flicker back): the newest model is re-rendered with the current view instead.
    void publish(const PublishedFrame& frame) noexcept override;
    void set_attributes(const std::vector<std::string>& names) override;

  private:
    // Remembers the view state handed out under a new tag (lock held).
    Choice hand_out(bool due);
    void publish_locked(const PublishedFrame& frame, FrameServer*& server, Frame& f);

    std::mutex mutex_;
    std::condition_variable changed_;
    FrameServer* server_ = nullptr;
    std::string snapshot_dir_;
    ViewState requested_;   // newest accepted from a client, or the configured view
    uint64_t requested_seq_ = 0;
    bool steered_ = false;  // a client has changed the view
    bool paused_ = false;
    bool due_ = false;      // a re-render is wanted
    bool wake_ = false;     // stop(): wait_rerender returns
    // A snapshot is pending: depth goes with the next full (not reduced) frame whose view_seq
    // is at least this one (the snapshot request's), and that frame is written to files.
    std::optional<uint64_t> snapshot_seq_;
    struct Handed {
        uint64_t tag, view_seq;
        ViewState view;
    };
    std::deque<Handed> handed_; // the last views handed out, by tag
    uint64_t next_tag_ = 1;
    uint64_t shown_seq_ = 0; // the newest view_seq of a re-render published
    std::vector<std::string> attributes_;
    uint64_t frames_ = 0, rerenders_ = 0, reduced_ = 0, stale_ = 0, snapshots_written_ = 0;
    std::string snapshot_error_; // the last failure to write a snapshot file
};

} // namespace fluidray::server
