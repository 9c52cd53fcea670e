// server/protocol.hpp — the wire protocol's constants and reply shape (docs/PROTOCOL.md is the
// full description); shared by the server, the C++ client and the tests.
#pragma once
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

namespace fluidray::server {

// Bumped on any incompatible change of a message; a hello with another version is refused.
constexpr int kProtocolVersion = 1;

// Error codes of a reply; the numbers are part of the protocol.
enum class ErrorCode : int {
    Ok = 0,
    BadRequest = 1,      // not JSON, not an object, a field of the wrong type, several parts
    UnknownRequest = 2,  // "type" names no request
    InvalidValue = 3,    // a parameter out of range, an unknown choice or key
    NotSteerer = 4,      // a steering request without the steering lease
    LeaseTaken = 5,      // another client holds the steering lease
    HelloFirst = 6,      // the server does not know this client (new, timed out, or restarted)
    VersionMismatch = 7, // the hello's protocol version is not the server's
    QueueFull = 8,       // the solver has not picked up its queued commands
    Forbidden = 9,       // the client's key (CURVE allow-list) does not allow this role
    TargetFailed = 10,   // the renderer could not apply an accepted request
    TooManyClients = 11, // the server's client table is full
};

// Lower-case name of a code ("ok", "bad_request", ...), sent beside the number.
const char* error_name(ErrorCode code) noexcept;

// {"type":"reply","request":..., "seq":..., "error":n, "code":"...", "message":"..."}; seq is
// echoed when the request carried one (null otherwise).
nlohmann::json make_reply(const std::string& request, const nlohmann::json& seq, ErrorCode code,
                          const std::string& message = "");

} // namespace fluidray::server
