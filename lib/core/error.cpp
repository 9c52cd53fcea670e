// Names of the stages, their default error codes, and the C++ form of an Error's what().
#include "fluidray/error.hpp"

namespace fluidray {

const char* stage_name(Stage s) noexcept {
    switch (s) {
    case Stage::Input:
        return "input";
    case Stage::Grid:
        return "grid";
    case Stage::Boundary:
        return "boundary";
    case Stage::Components:
        return "components";
    case Stage::Smoothing:
        return "smoothing";
    case Stage::Scaling:
        return "scaling";
    case Stage::Kernels:
        return "kernels";
    case Stage::Density:
        return "density";
    case Stage::Render:
        return "render";
    case Stage::IO:
        return "io";
    case Stage::Parallel:
        return "parallel";
    case Stage::Adaptor:
        return "adaptor";
    }
    return "unknown";
}

ErrorCode default_code(Stage s) noexcept {
    switch (s) {
    case Stage::Input:
    case Stage::Adaptor:
        return ErrorCode::InvalidArgument;
    case Stage::Render:
        return ErrorCode::Render;
    case Stage::IO:
        return ErrorCode::IO;
    case Stage::Parallel:
        return ErrorCode::MPI;
    default:
        return ErrorCode::Preprocess;
    }
}

namespace {

std::string what_text(Stage stage, int rank, const std::string& message) {
    std::string w = rank >= 0 ? "rank " + std::to_string(rank) + ": " : std::string();
    return w + stage_name(stage) + ": " + message;
}

} // namespace

Error::Error(Stage stage, ErrorCode code, const std::string& message, int rank)
    : std::runtime_error(what_text(stage, rank, message)), stage_(stage), code_(code), rank_(rank),
      message_(message) {}

} // namespace fluidray
