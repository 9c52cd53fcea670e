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

// Messages quote tokens from files and clients as they came; a NUL would cut what() short and
// control bytes would garble a terminal or a log line, so every byte below 0x20 and 0x7f is
// written as \xNN. A message stays one printable line.
std::string printable(const std::string& message) {
    static const char hex[] = "0123456789abcdef";
    std::string out;
    out.reserve(message.size());
    for (const char ch : message) {
        const auto c = static_cast<unsigned char>(ch);
        if (c < 0x20 || c == 0x7f) {
            out += "\\x";
            out += hex[c >> 4];
            out += hex[c & 15];
        } else {
            out += ch;
        }
    }
    return out;
}

std::string what_text(Stage stage, int rank, const std::string& message) {
    std::string w = rank >= 0 ? "rank " + std::to_string(rank) + ": " : std::string();
    return w + stage_name(stage) + ": " + message;
}

} // namespace

Error::Error(Stage stage, ErrorCode code, const std::string& message, int rank)
    : std::runtime_error(what_text(stage, rank, printable(message))), stage_(stage), code_(code),
      rank_(rank), message_(printable(message)) {}

} // namespace fluidray
