// Backend: what a fluidray_context does with frames. libfluidray links the in-situ pipeline
// (insitu.cpp), libfluidray_stub the recorder (stub.cpp); fluidray.cpp is shared by both.
#pragma once
#include "fluidray/error.hpp"
#include "fluidray/fluidray.h"
#include "settings.hpp"
#include <cstdint>
#include <memory>
#include <string>

namespace fluidray::detail {

// An error with the exact status the C caller gets (the message names the argument).
class ApiError : public Error {
  public:
    ApiError(fluidray_status status, const std::string& message)
        : Error(Stage::Adaptor, message), status_(status) {}
    fluidray_status status() const noexcept { return status_; }

  private:
    fluidray_status status_;
};

// The status and the caller-facing message ("<stage>: ..." except for adaptor errors) of the
// exception being handled; call inside a catch block only.
fluidray_status current_exception_status(std::string& message) noexcept;

class Backend {
  public:
    virtual ~Backend() = default;
    // Checks, preprocesses, renders and writes one frame; collective. Throws fluidray::Error.
    // `frame` is the caller's struct already read to this library's size (struct_size checked).
    virtual void execute(const fluidray_frame& frame) = 0;
    // Renders the last model again with the current settings; collective.
    virtual void render_again() = 0;
    // The last image on rank 0 (rgba NULL on other ranks). Throws when there is none.
    virtual void image(const uint8_t** rgba, int32_t* width, int32_t* height) = 0;
    // Writes the last image to `path` on rank 0.
    virtual void write_image(const std::string& path) = 0;
    // Counters and timings so far.
    virtual fluidray_info info() const = 0;
};

// Creates the backend of this library for the (already checked) settings; it keeps a
// reference to them, so setters take effect at the next frame. Collective over settings.comm.
std::unique_ptr<Backend> make_backend(const Settings& settings);

// True in libfluidray_stub.
bool is_stub_backend();

} // namespace fluidray::detail
