// server/engine_link.cpp — view hand-over between the server thread and the engine's thread,
// and PublishedFrame -> Frame.
#include "server/engine_link.hpp"

namespace fluidray::server {

namespace {

Eigen::Vector3d vec3(const nlohmann::json& j, const Eigen::Vector3d& fallback) {
    if (!j.is_array() || j.size() != 3) return fallback;
    for (const auto& e : j)
        if (!e.is_number()) return fallback;
    return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()};
}

} // namespace

ViewSettings to_engine_view(const ViewState& v) {
    ViewSettings e;
    e.width = v.width;
    e.height = v.height;
    e.mode = v.mode;
    e.color_by = v.color_by;
    e.colormap = v.colormap;
    e.auto_range = v.auto_range;
    e.range_min = v.range_min;
    e.range_max = v.range_max;
    e.camera_auto = v.camera_auto;
    e.auto_fov_deg = v.auto_fov_deg;
    e.camera = v.camera;
    return e;
}

EngineLink::EngineLink(const ViewState& initial) : requested_(initial), rendering_(initial) {}

void EngineLink::attach(FrameServer* server) {
    std::lock_guard<std::mutex> lock(mutex_);
    server_ = server;
}

Reply EngineLink::apply(const Request& r) {
    std::lock_guard<std::mutex> lock(mutex_);
    switch (r.kind) {
    case Request::Kind::Set:
        requested_ = r.view;
        requested_seq_ = r.view_seq;
        break;
    case Request::Kind::PauseView:
        paused_ = true;
        break;
    case Request::Kind::ResumeView:
        paused_ = false;
        break;
    case Request::Kind::Snapshot:
        depth_wanted_ = true;
        break;
    }
    return {};
}

std::vector<std::string> EngineLink::attributes() {
    std::lock_guard<std::mutex> lock(mutex_);
    return attributes_;
}

nlohmann::json EngineLink::stats() {
    std::lock_guard<std::mutex> lock(mutex_);
    return {{"frames", frames_},
            {"rerenders", rerenders_},
            {"paused", paused_},
            {"rendering_view_seq", rendering_seq_}};
}

EngineLink::Next EngineLink::next_view() {
    std::lock_guard<std::mutex> lock(mutex_);
    Next n;
    n.changed = !handed_out_ || requested_seq_ != rendering_seq_;
    handed_out_ = true;
    rendering_ = requested_;
    rendering_seq_ = requested_seq_;
    n.state = rendering_;
    n.view = to_engine_view(rendering_);
    n.view_seq = rendering_seq_;
    n.paused = paused_;
    return n;
}

void EngineLink::set_attributes(std::vector<std::string> names) {
    std::lock_guard<std::mutex> lock(mutex_);
    attributes_ = std::move(names);
}

FrameSink EngineLink::sink() {
    return [this](const PublishedFrame& p) {
        try {
            publish(p);
        } catch (...) { // the engine's sink must not throw; a frame lost to bad_alloc is fine
        }
    };
}

void EngineLink::publish(const PublishedFrame& p) {
    if (!p.image) return;
    Frame f;
    FrameServer* server;
    {
        std::lock_guard<std::mutex> lock(mutex_);
        server = server_;
        f.view = rendering_;
        f.view_seq = rendering_seq_;
        if (depth_wanted_) f.depth = p.image->depth;
        depth_wanted_ = false;
        ++frames_;
        rerenders_ += p.rerender;
    }
    if (!server) return;
    f.width = p.image->width;
    f.height = p.image->height;
    f.rgba = p.image->rgba;
    f.step = p.step < 0 ? 0 : static_cast<uint64_t>(p.step);
    f.time = p.time;
    const nlohmann::json stats = p.stats_json ? nlohmann::json::parse(*p.stats_json, nullptr, false)
                                              : nlohmann::json();
    if (stats.is_object()) {
        f.render_s = stats.value("render_s", 0.0);
        const auto pre = stats.find("preprocess_s");
        if (!p.rerender && pre != stats.end() && pre->is_object())
            f.preprocess_s = pre->value("total", 0.0);
        const auto cam = stats.find("camera");
        if (cam != stats.end() && cam->is_object()) { // the camera used (the automatic one)
            f.view.camera.eye = vec3(cam->value("eye", nlohmann::json()), f.view.camera.eye);
            f.view.camera.target =
                vec3(cam->value("target", nlohmann::json()), f.view.camera.target);
            f.view.camera.up = vec3(cam->value("up", nlohmann::json()), f.view.camera.up);
            f.view.camera.fov_deg = cam->value("fov_deg", f.view.camera.fov_deg);
        }
    }
    server->publish(std::move(f));
}

} // namespace fluidray::server
