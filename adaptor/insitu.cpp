// The in-situ backend of libfluidray: turns the C structs into the engine's views and settings
// and calls the engine (lib/insitu); it owns no policy of its own.
#include "fluidray/insitu.hpp"
#include "backend.hpp"
#include "fluidray/io.hpp"
#include "views.hpp"

namespace fluidray::detail {

namespace {

class InSituBackend final : public Backend {
  public:
    explicit InSituBackend(const Settings& settings)
        : settings_(settings), engine_(settings.comm) {}

    void execute(const fluidray_frame& frame) override {
        engine_.execute([&] { return frame_input(frame); }, settings_.engine);
    }

    void render_again() override { engine_.render_again(settings_.engine.view, settings_.engine); }

    void image(const uint8_t** rgba, int32_t* width, int32_t* height) override {
        const Image* img = engine_.image();
        if (img == nullptr && engine_.counters().rank != 0) return;
        if (img == nullptr)
            throw Error(Stage::Adaptor, ErrorCode::InvalidOperation,
                        "no image yet: set keep_image or an output, then call fluidray_execute");
        *rgba = img->rgba.data();
        *width = img->width;
        *height = img->height;
    }

    void write_image(const std::string& path) override {
        if (engine_.counters().rank != 0) return;
        const Image* img = engine_.image();
        if (img == nullptr)
            throw Error(Stage::Adaptor, ErrorCode::InvalidOperation,
                        "no image yet to write to '" + path + "'");
        fluidray::write_image(path, *img);
    }

    fluidray_info info() const override {
        const EngineCounters c = engine_.counters();
        fluidray_info i{};
        i.execute_calls = c.execute_calls;
        i.frames_processed = c.frames_processed;
        i.frames_rendered = c.frames_rendered;
        i.last_step = c.last_step;
        i.last_time = c.last_time;
        i.last_owned = c.last_owned;
        i.last_ghosts = c.last_ghosts;
        i.last_particles = c.last_particles;
        i.thick_particles = c.thick_particles;
        i.preprocess_s = c.preprocess_s;
        i.render_s = c.render_s;
        i.gather_s = c.gather_s;
        i.rank = c.rank;
        i.size = c.size;
        return i;
    }

  private:
    const Settings& settings_;
    InSituEngine engine_;
};

} // namespace

std::unique_ptr<Backend> make_backend(const Settings& settings) {
    return std::make_unique<InSituBackend>(settings);
}

bool is_stub_backend() {
    return false;
}

} // namespace fluidray::detail
