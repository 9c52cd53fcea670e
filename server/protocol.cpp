// server/protocol.cpp — error names and the reply shape.
#include "server/protocol.hpp"

namespace fluidray::server {

const char* error_name(ErrorCode code) noexcept {
    switch (code) {
    case ErrorCode::Ok:
        return "ok";
    case ErrorCode::BadRequest:
        return "bad_request";
    case ErrorCode::UnknownRequest:
        return "unknown_request";
    case ErrorCode::InvalidValue:
        return "invalid_value";
    case ErrorCode::NotSteerer:
        return "not_steerer";
    case ErrorCode::LeaseTaken:
        return "lease_taken";
    case ErrorCode::HelloFirst:
        return "hello_first";
    case ErrorCode::VersionMismatch:
        return "version_mismatch";
    case ErrorCode::QueueFull:
        return "queue_full";
    case ErrorCode::Forbidden:
        return "forbidden";
    case ErrorCode::TargetFailed:
        return "target_failed";
    case ErrorCode::TooManyClients:
        return "too_many_clients";
    }
    return "unknown";
}

nlohmann::json make_reply(const std::string& request, const nlohmann::json& seq, ErrorCode code,
                          const std::string& message) {
    return {{"type", "reply"},
            {"request", request},
            {"seq", seq},
            {"error", static_cast<int>(code)},
            {"code", error_name(code)},
            {"message", message}};
}

} // namespace fluidray::server
