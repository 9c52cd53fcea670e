// server/frame_server.hpp — the frame server: one thread that owns every ZeroMQ socket, serves
// the newest frame to any number of watchers with per-client credit, takes steering from the
// one client holding the lease, and queues commands for the solver. docs/PROTOCOL.md is the
// wire protocol.
#pragma once
#include "server/steering.hpp"
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace fluidray::server {

// A server that cannot start (endpoint refused or in use, bad key file, bad allow-list).
class ServerError : public std::runtime_error {
  public:
    explicit ServerError(const std::string& message)
        : std::runtime_error("server: " + message) {}
};

// Knobs of the server; times in seconds.
struct ServerConfig {
    // tcp://127.0.0.1:PORT (":*" picks a free port; endpoint() tells which), ipc://PATH.
    std::string endpoint = "tcp://127.0.0.1:5560";
    bool allow_remote = false;  // bind a non-loopback TCP address; refused unless set
    double heartbeat_s = 1.0;   // how often clients are asked to send something (ping)
    double client_timeout_s = 5.0; // silence after which a client is forgotten, lease released
    int64_t max_message_bytes = 65536; // ZMQ_MAXMSGSIZE: a larger message drops its connection
    int max_clients = 64;              // hellos beyond it are refused
    std::size_t solver_queue_capacity = 64;
    // CURVE: both files set = encryption and an allow-list of client keys; neither = off.
    std::string curve_secret_key_file; // the server's secret key, Z85 (write_keypair)
    std::string curve_allow_list_file; // lines "<client public key, Z85> watch|steer"
    ViewState view;                     // the initial view
    std::vector<SolverParameter> solver_parameters; // what "solver set" may name
};

// Counters since construction (read any time, from any thread).
struct ServerStats {
    uint64_t published = 0;        // publish() calls accepted
    uint64_t mailbox_replaced = 0; // frames replaced in the mailbox before the server took them
    uint64_t rejected = 0;         // publish() calls with inconsistent pixels
    uint64_t frames_sent = 0;      // frame messages sent, over all clients
    uint64_t frames_dropped = 0;   // frames a client never got because a newer one won
    uint64_t encodes = 0;
    double encode_s_last = 0.0;
    uint64_t requests = 0;  // client messages handled
    uint64_t errors = 0;    // replies with an error code
    uint64_t replies_dropped = 0; // replies not sent: the client's outgoing queue was full
    int clients = 0;
    bool lease_held = false;
};

class FrameServer {
  public:
    // Binds and starts the server thread. `target` (may be null: steering is then refused)
    // must outlive the server. Throws ServerError.
    FrameServer(ServerConfig config, SteeringTarget* target);
    ~FrameServer();
    FrameServer(const FrameServer&) = delete;
    FrameServer& operator=(const FrameServer&) = delete;

    // The bound endpoint, with the port resolved ("tcp://127.0.0.1:41234").
    const std::string& endpoint() const noexcept;
    // The server's CURVE public key (Z85), empty without CURVE.
    const std::string& public_key() const noexcept;

    // Hands a frame to the server thread and returns at once: it never waits for a socket or a
    // client. A frame still in the one-slot mailbox is replaced (newest wins). Thread-safe.
    void publish(Frame frame) noexcept;
    // True while at least one client is connected: nobody watching means nothing to render.
    bool watched() const noexcept;
    // The next queued solver command, if any; the solver calls this at its own pace.
    std::optional<SolverCommand> next_solver_command();
    // The current (steered) view state and its sequence number.
    ViewState view() const;
    uint64_t view_seq() const;
    ServerStats stats() const;
    // The renderer's own view while no client has steered (view_seq 0): "set" and "list"
    // start from it. Ignored once steered.
    void follow_view(const ViewState& view);
    // Adds a parameter "solver set" may name, or replaces the one of that name (the solver
    // reports its current value so; "list" shows it).
    void declare_solver_parameter(const SolverParameter& parameter);

    struct Impl;

  private:
    std::unique_ptr<Impl> impl_;
};

} // namespace fluidray::server
