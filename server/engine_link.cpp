// server/engine_link.cpp — view hand-over between the server thread and the engine's threads,
// and PublishedFrame -> Frame.
#include "server/engine_link.hpp"
#include "fluidray/io.hpp"
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>

namespace fluidray::server {

namespace {

Eigen::Vector3d vec3(const nlohmann::json& j, const Eigen::Vector3d& fallback) {
    if (!j.is_array() || j.size() != 3) return fallback;
    for (const auto& e : j)
        if (!e.is_number()) return fallback;
    return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()};
}

// The server's view state with the engine's view settings (iso and encoding kept).
ViewState with_engine_view(ViewState s, const ViewSettings& e) {
    s.width = e.width;
    s.height = e.height;
    s.mode = e.mode;
    s.color_by = e.color_by;
    s.colormap = e.colormap;
    s.auto_range = e.auto_range;
    s.range_min = e.range_min;
    s.range_max = e.range_max;
    s.camera_auto = e.camera_auto;
    s.auto_fov_deg = e.auto_fov_deg;
    s.camera = e.camera;
    return s;
}

constexpr std::size_t kHandedKept = 64; // frames in flight at once are far fewer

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

EngineLink::EngineLink(const ViewState& initial, std::string snapshot_dir)
    : snapshot_dir_(std::move(snapshot_dir)), requested_(initial) {}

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
        steered_ = true;
        // iso applies from the next solver step (it changes the model); anything else is a
        // re-render of the cached one.
        due_ = due_ || std::any_of(r.changed.begin(), r.changed.end(),
                                   [](const std::string& k) { return k != "iso"; });
        break;
    case Request::Kind::PauseView:
        paused_ = true;
        break;
    case Request::Kind::ResumeView:
        paused_ = false;
        due_ = true; // show the current state at once
        break;
    case Request::Kind::Snapshot:
        // Depth goes with the first full frame that reflects every change before the request.
        snapshot_seq_ = snapshot_seq_ ? std::max(*snapshot_seq_, r.view_seq) : r.view_seq;
        due_ = true; // a frame that reflects the request, without waiting for the solver
        changed_.notify_all();
        return {ErrorCode::Ok, "", {{"renders", true}}};
    }
    changed_.notify_all();
    return {};
}

std::vector<std::string> EngineLink::attributes() {
    std::lock_guard<std::mutex> lock(mutex_);
    return attributes_;
}

nlohmann::json EngineLink::stats() {
    std::lock_guard<std::mutex> lock(mutex_);
    nlohmann::json j = {{"frames", frames_},
                        {"rerenders", rerenders_},
                        {"reduced", reduced_},
                        {"stale_dropped", stale_},
                        {"paused", paused_},
                        {"snapshots_written", snapshots_written_}};
    if (!snapshot_error_.empty()) j["snapshot_error"] = snapshot_error_;
    return j;
}

LiveView::Choice EngineLink::hand_out(bool due) {
    Choice c;
    c.due = due;
    c.watched = server_ && server_->watched() && !paused_;
    c.view = to_engine_view(requested_);
    c.iso = requested_.iso;
    c.tag = next_tag_++;
    handed_.push_back({c.tag, requested_seq_, requested_});
    if (handed_.size() > kHandedKept) handed_.pop_front();
    return c;
}

LiveView::Choice EngineLink::frame_view(const ViewSettings& configured, double iso) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!steered_) { // the solver's settings, which its setters may have changed
        requested_ = with_engine_view(requested_, configured);
        requested_.iso = iso;
        if (server_) server_->follow_view(requested_);
    }
    return hand_out(false);
}

LiveView::Choice EngineLink::wait_rerender(double timeout_s) {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait_for(lock, std::chrono::duration<double>(timeout_s),
                      [&] { return wake_ || (due_ && !paused_); });
    wake_ = false;
    if (!due_ || paused_) return {};
    due_ = false;
    return hand_out(true);
}

bool EngineLink::rerender_due() {
    std::lock_guard<std::mutex> lock(mutex_);
    return due_ && !paused_;
}

void EngineLink::stop() {
    std::lock_guard<std::mutex> lock(mutex_);
    wake_ = true;
    changed_.notify_all();
}

void EngineLink::set_attributes(const std::vector<std::string>& names) {
    std::lock_guard<std::mutex> lock(mutex_);
    attributes_ = names;
}

void EngineLink::publish(const PublishedFrame& p) noexcept {
    if (!p.image) return;
    try {
        FrameServer* server = nullptr;
        Frame f;
        {
            std::lock_guard<std::mutex> lock(mutex_);
            publish_locked(p, server, f);
        }
        if (server) server->publish(std::move(f));
    } catch (...) { // must not throw; a frame lost to bad_alloc is fine
    }
}

void EngineLink::publish_locked(const PublishedFrame& p, FrameServer*& server, Frame& f) {
    auto it = std::find_if(handed_.begin(), handed_.end(),
                           [&](const Handed& h) { return h.tag == p.view_tag; });
    // Untagged (render_again of the solver's own view): the current state, unsteered.
    f.view = it != handed_.end() ? it->view : requested_;
    f.view_seq = it != handed_.end() ? it->view_seq : 0;
    if (!p.rerender && f.view_seq < shown_seq_) {
        ++stale_;
        due_ = true; // the new model, with the view clients already see
        changed_.notify_all();
        return;
    }
    if (p.rerender) shown_seq_ = std::max(shown_seq_, f.view_seq);
    ++frames_;
    rerenders_ += p.rerender;
    reduced_ += p.reduced;
    f.reduced = p.reduced;
    f.width = p.image->width;
    f.height = p.image->height;
    f.rgba = p.image->rgba;
    f.step = p.step < 0 ? 0 : static_cast<uint64_t>(p.step);
    f.time = p.time;
    const bool with_depth = snapshot_seq_ && !p.reduced && f.view_seq >= *snapshot_seq_ &&
                            p.image->depth.size() == p.image->rgba.size() / 4;
    if (with_depth) {
        f.depth = p.image->depth;
        snapshot_seq_.reset();
    }
    const nlohmann::json stats = p.stats_json ? nlohmann::json::parse(*p.stats_json, nullptr, false)
                                              : nlohmann::json();
    if (stats.is_object()) {
        f.render_s = stats.value("render_s", 0.0);
        const auto pre = stats.find("preprocess_s");
        if (!p.rerender && pre != stats.end() && pre->is_object())
            f.preprocess_s = pre->value("total", 0.0);
        const auto blocked = stats.find("blocked_s");
        if (blocked != stats.end() && blocked->is_number()) f.blocked_s = blocked->get<double>();
        const auto cam = stats.find("camera");
        if (cam != stats.end() && cam->is_object()) { // the camera used (the automatic one)
            f.view.camera.eye = vec3(cam->value("eye", nlohmann::json()), f.view.camera.eye);
            f.view.camera.target =
                vec3(cam->value("target", nlohmann::json()), f.view.camera.target);
            f.view.camera.up = vec3(cam->value("up", nlohmann::json()), f.view.camera.up);
            f.view.camera.fov_deg = cam->value("fov_deg", f.view.camera.fov_deg);
        }
    }
    if (with_depth && !snapshot_dir_.empty()) {
        // Rank 0 keeps a lossless copy: the PNG and the depth (EXR), named by step and view.
        namespace fs = std::filesystem;
        const fs::path dir = fs::path(snapshot_dir_) / "snapshots";
        char name[96];
        std::snprintf(name, sizeof name, "snapshot_%06llu_%llu",
                      static_cast<unsigned long long>(f.step),
                      static_cast<unsigned long long>(f.view_seq));
        try {
            fs::create_directories(dir);
            write_image((dir / (std::string(name) + ".png")).string(), *p.image);
            write_depth((dir / (std::string(name) + ".exr")).string(), *p.image);
            ++snapshots_written_;
        } catch (const std::exception& e) {
            snapshot_error_ = e.what();
        }
    }
    server = server_;
}

} // namespace fluidray::server
