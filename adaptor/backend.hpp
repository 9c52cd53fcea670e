// Backend: what a fluidray_context does with frames. libfluidray runs the in-situ engine
// (insitu.cpp), libfluidray_stub the recorder (stub.cpp); fluidray.cpp is shared by both.
// Backends throw fluidray::Error; the one formatter in fluidray.cpp turns it into the status and
// message the C caller gets.
#pragma once
#include "fluidray/error.hpp"
#include "fluidray/fluidray.h"
#include "settings.hpp"
#include <cstdint>
#include <memory>
#include <string>

namespace fluidray::detail {

class Backend {
  public:
    virtual ~Backend() = default;
    // Checks, preprocesses, renders and writes one frame; collective. `frame` is the caller's
    // struct already read to this library's size (struct_size checked).
    virtual void execute(const fluidray_frame& frame) = 0;
    // Renders the last model again with the current settings; collective.
    virtual void render_again() = 0;
    // The last image on rank 0 (rgba NULL on other ranks). Throws when there is none.
    virtual void image(const uint8_t** rgba, int32_t* width, int32_t* height) = 0;
    // Writes the last image to `path` on rank 0.
    virtual void write_image(const std::string& path) = 0;
    // Counters and timings so far (last_status and frames_failed are the context's).
    virtual fluidray_info info() const = 0;
    // Waits for the frame running in the background (async mode) and throws its error, if it
    // failed; returns at once without one. Collective.
    virtual void wait() = 0;
    // The next solver command queued by a steering client (rank 0's queue, broadcast: the same
    // on every rank); kind FLUIDRAY_COMMAND_NONE when there is none or no server. Collective.
    // Fills every field but struct_size.
    virtual fluidray_command next_command() = 0;
    // Declares a solver parameter clients may set (or updates its value); arguments checked by
    // the caller. No-op without a server.
    virtual void declare_parameter(const std::string& name, double min, double max, double value,
                                   const std::string& description) = 0;
    // The server's bound endpoint on rank 0; "" elsewhere or without a server.
    virtual const std::string& server_endpoint() const = 0;
};

// Creates the backend of this library for the (already checked) settings; it keeps a
// reference to them, so setters take effect at the next frame. Collective over settings.comm.
std::unique_ptr<Backend> make_backend(const Settings& settings);

// True in libfluidray_stub.
bool is_stub_backend();

} // namespace fluidray::detail
