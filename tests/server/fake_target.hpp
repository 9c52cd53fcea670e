// tests/server/fake_target.hpp — a SteeringTarget that "renders" a synthetic image whose
// colours encode the view (mode, colormap, fov), so a test can see a setting in the pixels.
#pragma once
#include "server/steering.hpp"
#include <algorithm>
#include <array>
#include <mutex>

namespace fluidray::server::test {

// The colour every pixel of the fake image carries, from the view (a gradient is added in
// alpha-free green so that the encoders get something to compress).
inline std::array<uint8_t, 3> fake_colour(const ViewState& v) {
    return {static_cast<uint8_t>(40 + 60 * static_cast<int>(v.mode)),
            static_cast<uint8_t>(40 + 80 * static_cast<int>(v.colormap)),
            static_cast<uint8_t>(std::min(255.0, v.camera.fov_deg * 2.0))};
}

class FakeTarget : public SteeringTarget {
  public:
    // Starts from the server's initial view (ServerConfig::view), as the engine would.
    explicit FakeTarget(const ViewState& initial = {}) : view_(initial) {}
    Reply apply(const Request& r) override {
        std::lock_guard<std::mutex> lock(mutex_);
        ++applied_;
        switch (r.kind) {
        case Request::Kind::Set:
            view_ = r.view;
            view_seq_ = r.view_seq;
            break;
        case Request::Kind::PauseView:
            paused_ = true;
            break;
        case Request::Kind::ResumeView:
            paused_ = false;
            break;
        case Request::Kind::Snapshot:
            return {ErrorCode::Ok, "", {{"written", false}}};
        }
        return {};
    }
    std::vector<std::string> attributes() override { return {"speed", "kind"}; }
    nlohmann::json stats() override {
        std::lock_guard<std::mutex> lock(mutex_);
        return {{"applied", applied_}, {"paused", paused_}};
    }

    // A frame of the current view; the automatic camera is a fixed one.
    Frame render(uint64_t step) {
        std::lock_guard<std::mutex> lock(mutex_);
        Frame f;
        f.view = view_;
        if (view_.camera_auto) {
            f.view.camera.eye = {1, 2, 3};
            f.view.camera.target = {0, 0, 0};
        }
        f.width = view_.width;
        f.height = view_.height;
        f.step = step;
        f.time = 0.001 * static_cast<double>(step);
        f.view_seq = view_seq_;
        f.render_s = 0.001;
        const auto c = fake_colour(f.view);
        f.rgba.resize(4ull * f.width * f.height);
        f.depth.assign(static_cast<std::size_t>(f.width) * f.height, 2.5f);
        for (int y = 0; y < f.height; ++y)
            for (int x = 0; x < f.width; ++x) {
                uint8_t* p = &f.rgba[4ull * (static_cast<std::size_t>(y) * f.width + x)];
                p[0] = c[0];
                p[1] = static_cast<uint8_t>(c[1] + (x * 16) / f.width); // a gentle gradient
                p[2] = c[2];
                p[3] = 255;
            }
        return f;
    }
    bool paused() {
        std::lock_guard<std::mutex> lock(mutex_);
        return paused_;
    }

  private:
    std::mutex mutex_;
    ViewState view_;
    uint64_t view_seq_ = 0;
    bool paused_ = false;
    int applied_ = 0;
};

} // namespace fluidray::server::test
