// server/frame_server.cpp — the server thread: a poll loop over the ROUTER socket, the ZAP
// handler (with CURVE) and an eventfd that publish() signals, so that no ZeroMQ socket is ever
// touched by another thread and publish() never waits on one.
#include "server/frame_server.hpp"
#include "server/curve.hpp"
#include "fluidray/names.hpp"
#include <atomic>
#include <chrono>
#include <deque>
#include <map>
#include <mutex>
#include <sys/eventfd.h>
#include <thread>
#include <unistd.h>
#include <zmq.hpp>
#include <zmq_addon.hpp>

namespace fluidray::server {

namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

constexpr const char* kZapEndpoint = "inproc://zeromq.zap.01";
constexpr const char* kZapDomain = "fluidray";
constexpr int kPollMs = 50;           // bounds how late a client timeout is noticed
constexpr int kMaxMessagesPerWake = 256; // fairness between clients and new frames
constexpr int kSendHighWater = 64;       // per client; credit keeps a frame + a few replies

double seconds_since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

// tcp://HOST:PORT with HOST loopback, unless remote binding was asked for; ipc:// always.
void check_endpoint(const std::string& endpoint, bool allow_remote) {
    if (endpoint.rfind("ipc://", 0) == 0 || endpoint.rfind("inproc://", 0) == 0) return;
    if (endpoint.rfind("tcp://", 0) != 0)
        throw ServerError("endpoint '" + endpoint + "': only tcp:// and ipc:// are served");
    const std::string rest = endpoint.substr(6);
    const auto colon = rest.rfind(':');
    if (colon == std::string::npos || colon + 1 == rest.size())
        throw ServerError("endpoint '" + endpoint + "': expected tcp://HOST:PORT");
    const std::string host = rest.substr(0, colon);
    const std::string port = rest.substr(colon + 1);
    // libzmq takes any digits (a port of 70000 wraps around): 1..65535 or "*".
    const bool digits = port.size() <= 5 && port.find_first_not_of("0123456789") == port.npos;
    if (port != "*" && !(digits && std::stoi(port) >= 1 && std::stoi(port) <= 65535))
        throw ServerError("endpoint '" + endpoint + "': the port must be 1..65535 or *");
    const bool loopback = host == "127.0.0.1" || host == "localhost" || host == "[::1]";
    if (!loopback && !allow_remote)
        throw ServerError("endpoint '" + endpoint +
                          "': not a loopback address; binding other interfaces must be asked "
                          "for explicitly (allow_remote)");
}

struct ClientState {
    uint64_t number = 0;     // shown to people ("client 3")
    bool may_steer = true;   // false for a CURVE key listed as watch
    bool credit = true;      // may receive one frame now
    uint64_t last_frame = 0; // id of the newest frame sent (or skipped at join)
    uint64_t sent = 0, dropped = 0;
    Clock::time_point last_seen;
    std::optional<uint64_t> snapshot_view_seq; // waiting for a frame reflecting it
    uint64_t snapshot_after = 0; // ... with a larger frame id (the renderer makes a new one)
    json snapshot_seq;                         // the request's seq, echoed in the snapshot
};

} // namespace

struct FrameServer::Impl {
    ServerConfig config;
    SteeringTarget* target;
    zmq::context_t context{1};
    zmq::socket_t router;
    zmq::socket_t zap;
    bool curve = false;
    std::map<std::string, Role> allow;
    int wake_fd = -1;
    std::string endpoint, public_key;
    std::thread thread;
    std::atomic<bool> stopping{false};

    // The mailbox: held only for a pointer swap by either side. While a snapshot is pending, a
    // frame with depth (the one the renderer made for it) is not replaced by a newer one but
    // moved aside into `held`, which the server thread takes first.
    std::mutex mailbox_mutex;
    std::unique_ptr<Frame> mailbox, held;
    std::atomic<int> snapshots_waiting{0}; // clients waiting for a snapshot (server thread)

    // Shared with other threads (view, solver queue, stats).
    mutable std::mutex state_mutex;
    ViewState view;
    uint64_t view_seq = 0;
    std::deque<SolverCommand> solver_queue;
    uint64_t solver_seq = 0;
    ServerStats stats;
    std::atomic<int> client_count{0};

    // Server thread only.
    std::unique_ptr<Frame> newest;
    uint64_t newest_id = 0;
    std::vector<uint8_t> newest_bytes; // newest frame encoded; empty = not yet
    std::map<std::string, ClientState> clients; // by ZeroMQ routing id
    std::string lease_holder;                   // routing id; empty = free
    uint64_t next_client_number = 1;

    Impl(ServerConfig c, SteeringTarget* t) : config(std::move(c)), target(t), view(config.view) {}

    void open_sockets();
    void run();
    void take_mailbox();
    void handle_zap();
    void handle_message(const std::string& id, zmq::message_t& payload);
    void handle_request(const std::string& id, ClientState& client, const std::string& type,
                        const json& request, const json& seq);
    bool send(const std::string& id, const json& message,
              const std::vector<const std::vector<uint8_t>*>& extra = {});
    void reply(const std::string& id, const std::string& request, const json& seq,
               ErrorCode code, const std::string& message = "", const json& data = {});
    bool ensure_encoded();
    json frame_header(const ClientState& client, const char* type) const;
    void offer_frame(const std::string& id, ClientState& client);
    void offer_snapshot(const std::string& id, ClientState& client);
    void forget(const std::string& id);
    // Queues a solver command (lock held by the caller); false when the queue is full.
    bool queue_command(SolverCommand cmd, bool always = false);
    std::string solver_paused_by; // the client whose "pause" holds the solver, if any
    void expire_clients();
    ViewState view_copy() const {
        std::lock_guard<std::mutex> lock(state_mutex);
        return view;
    }
    uint64_t view_seq_copy() const {
        std::lock_guard<std::mutex> lock(state_mutex);
        return view_seq;
    }
    void count(uint64_t ServerStats::*field, uint64_t n = 1) {
        std::lock_guard<std::mutex> lock(state_mutex);
        stats.*field += n;
    }
};

void FrameServer::Impl::open_sockets() {
    check_endpoint(config.endpoint, config.allow_remote);
    if (config.curve_secret_key_file.empty() != config.curve_allow_list_file.empty())
        throw ServerError("CURVE needs both a secret key file and an allow-list");
    std::string secret;
    if (!config.curve_secret_key_file.empty()) {
        secret = read_key_file(config.curve_secret_key_file);
        public_key = public_key_of(secret);
        allow = read_allow_list(config.curve_allow_list_file);
        curve = true;
    }
    try {
        if (curve) {
            // The handler is bound before the ROUTER so that no handshake can ever find the
            // context without one (libzmq would then accept every key).
            zap = zmq::socket_t(context, zmq::socket_type::rep);
            zap.set(zmq::sockopt::linger, 0);
            zap.bind(kZapEndpoint);
        }
        router = zmq::socket_t(context, zmq::socket_type::router);
        router.set(zmq::sockopt::linger, 0);
        router.set(zmq::sockopt::router_mandatory, 1);
        router.set(zmq::sockopt::sndhwm, kSendHighWater);
        router.set(zmq::sockopt::maxmsgsize, config.max_message_bytes);
        router.set(zmq::sockopt::heartbeat_ivl, static_cast<int>(config.heartbeat_s * 1000));
        router.set(zmq::sockopt::heartbeat_timeout,
                   static_cast<int>(config.client_timeout_s * 1000));
        if (curve) {
            router.set(zmq::sockopt::curve_server, true);
            router.set(zmq::sockopt::curve_secretkey, secret);
            router.set(zmq::sockopt::zap_domain, kZapDomain);
        }
        router.bind(config.endpoint);
        endpoint = router.get(zmq::sockopt::last_endpoint);
    } catch (const zmq::error_t& e) {
        throw ServerError("cannot bind '" + config.endpoint + "': " + e.what());
    }
    wake_fd = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
    if (wake_fd < 0) throw ServerError("cannot create an eventfd");
}

void FrameServer::Impl::run() {
    while (!stopping.load()) {
        std::vector<zmq::pollitem_t> items = {{router.handle(), 0, ZMQ_POLLIN, 0},
                                              {nullptr, wake_fd, ZMQ_POLLIN, 0}};
        if (curve) items.push_back({zap.handle(), 0, ZMQ_POLLIN, 0});
        try {
            zmq::poll(items.data(), items.size(), std::chrono::milliseconds(kPollMs));
        } catch (const zmq::error_t&) {
            continue; // EINTR
        }
        if (items[1].revents & ZMQ_POLLIN) {
            uint64_t n;
            if (::read(wake_fd, &n, sizeof n) < 0) { /* already drained */
            }
            take_mailbox();
        }
        if (curve && (items[2].revents & ZMQ_POLLIN)) handle_zap();
        for (int i = 0; i < kMaxMessagesPerWake && (items[0].revents & ZMQ_POLLIN); ++i) {
            std::vector<zmq::message_t> parts;
            try {
                if (!zmq::recv_multipart(router, std::back_inserter(parts),
                                         zmq::recv_flags::dontwait))
                    break;
            } catch (const zmq::error_t&) {
                break;
            }
            count(&ServerStats::requests);
            if (parts.size() < 2) continue; // no routing id or an empty message
            const std::string id = parts[0].to_string();
            if (parts.size() != 2) {
                reply(id, "", nullptr, ErrorCode::BadRequest,
                      "a request is one message part of JSON");
                continue;
            }
            try {
                handle_message(id, parts[1]);
            } catch (const std::exception& e) {
                // Whatever a client sent, the server thread lives on (and says why).
                count(&ServerStats::errors);
                try {
                    reply(id, "", nullptr, ErrorCode::BadRequest, e.what());
                } catch (const std::exception&) {
                }
            }
        }
        expire_clients();
    }
}

void FrameServer::Impl::take_mailbox() {
    std::unique_ptr<Frame> frames[2];
    {
        std::lock_guard<std::mutex> lock(mailbox_mutex);
        frames[0] = std::move(held);
        frames[1] = std::move(mailbox);
    }
    for (auto& frame : frames) { // a held snapshot frame first, then the newest
        if (!frame) continue;
        newest = std::move(frame);
        ++newest_id;
        newest_bytes.clear();
        for (auto& [id, client] : clients) {
            if (client.snapshot_view_seq) offer_snapshot(id, client);
            if (client.credit) offer_frame(id, client);
        }
    }
}

bool FrameServer::Impl::ensure_encoded() {
    if (!newest) return false;
    if (!newest_bytes.empty()) return true;
    const auto t0 = Clock::now();
    try {
        newest_bytes = encode(newest->rgba.data(), newest->width, newest->height,
                              newest->view.encoding, newest->view.quality);
    } catch (const std::exception&) {
        newest.reset();
        count(&ServerStats::rejected);
        return false;
    }
    std::lock_guard<std::mutex> lock(state_mutex);
    ++stats.encodes;
    stats.encode_s_last = seconds_since(t0);
    return true;
}

json FrameServer::Impl::frame_header(const ClientState& client, const char* type) const {
    const Frame& f = *newest;
    double encode_s;
    {
        std::lock_guard<std::mutex> lock(state_mutex);
        encode_s = stats.encode_s_last;
    }
    return {{"type", type},
            {"protocol", kProtocolVersion},
            {"frame_id", newest_id},
            {"step", f.step},
            {"time", f.time},
            {"view_seq", f.view_seq},
            {"camera", camera_json(f.view.camera)},
            {"camera_auto", f.view.camera_auto},
            {"mode", name_of(f.view.mode)},
            {"color_by", f.view.color_by},
            {"colormap", name_of(f.view.colormap)},
            {"width", f.width},
            {"height", f.height},
            {"encoding", encoding_name(f.view.encoding)},
            {"quality", f.view.quality},
            {"bytes", newest_bytes.size()},
            {"timings", {{"preprocess_s", f.preprocess_s},
                         {"render_s", f.render_s},
                         {"encode_s", encode_s},
                         {"blocked_s", f.blocked_s >= 0 ? json(f.blocked_s) : json(nullptr)}}},
            {"reduced", f.reduced},
            {"dropped", client.dropped}};
}

void FrameServer::Impl::offer_frame(const std::string& id, ClientState& client) {
    if (!client.credit || !newest || newest_id <= client.last_frame) return;
    if (!ensure_encoded()) return;
    const uint64_t missed = newest_id - client.last_frame - 1;
    client.dropped += missed;
    if (!send(id, frame_header(client, "frame"), {&newest_bytes})) {
        client.dropped -= missed; // nothing went out: the frame stays on offer
        return;
    }
    client.credit = false;
    client.last_frame = newest_id;
    ++client.sent;
    std::lock_guard<std::mutex> lock(state_mutex);
    ++stats.frames_sent;
    stats.frames_dropped += missed;
}

void FrameServer::Impl::offer_snapshot(const std::string& id, ClientState& client) {
    // The full frame only: a reduced one (the fast frame after a change) is never a snapshot.
    if (!newest || newest->reduced || newest->view_seq < *client.snapshot_view_seq ||
        newest_id <= client.snapshot_after)
        return;
    std::vector<uint8_t> png;
    try {
        png = encode(newest->rgba.data(), newest->width, newest->height, Encoding::Png, 100);
    } catch (const std::exception&) {
        return;
    }
    json header = frame_header(client, "snapshot");
    header["encoding"] = "png";
    header["bytes"] = png.size();
    header["seq"] = client.snapshot_seq;
    std::vector<uint8_t> depth;
    const std::size_t pixels = static_cast<std::size_t>(newest->width) * newest->height;
    std::vector<const std::vector<uint8_t>*> extra = {&png};
    if (newest->depth.size() == pixels) {
        const auto* p = reinterpret_cast<const uint8_t*>(newest->depth.data());
        depth.assign(p, p + pixels * sizeof(float));
        extra.push_back(&depth);
        header["depth"] = "float32";
    }
    send(id, header, extra);
    client.snapshot_view_seq.reset();
    --snapshots_waiting;
}

bool FrameServer::Impl::send(const std::string& id, const json& message,
                             const std::vector<const std::vector<uint8_t>*>& extra) {
    const std::string text = message.dump();
    try {
        if (!router.send(zmq::buffer(id), zmq::send_flags::sndmore | zmq::send_flags::dontwait))
            return false; // this client's queue is full: drop, never wait
        router.send(zmq::buffer(text),
                    extra.empty() ? zmq::send_flags::dontwait
                                  : zmq::send_flags::sndmore | zmq::send_flags::dontwait);
        for (std::size_t i = 0; i < extra.size(); ++i)
            router.send(zmq::buffer(*extra[i]), i + 1 == extra.size()
                                                    ? zmq::send_flags::dontwait
                                                    : zmq::send_flags::sndmore |
                                                          zmq::send_flags::dontwait);
        return true;
    } catch (const zmq::error_t&) {
        return false; // EHOSTUNREACH: the peer is gone
    }
}

void FrameServer::Impl::reply(const std::string& id, const std::string& request, const json& seq,
                              ErrorCode code, const std::string& message, const json& data) {
    json r = make_reply(request, seq, code, message);
    if (data.is_object()) r.update(data);
    if (code != ErrorCode::Ok) count(&ServerStats::errors);
    // A client that does not read has at most kSendHighWater messages queued: the rest of its
    // replies are dropped (and counted), never queued without bound.
    if (!send(id, r)) count(&ServerStats::replies_dropped);
}

void FrameServer::Impl::handle_zap() {
    std::vector<zmq::message_t> parts;
    try {
        if (!zmq::recv_multipart(zap, std::back_inserter(parts), zmq::recv_flags::dontwait))
            return;
    } catch (const zmq::error_t&) {
        return;
    }
    // RFC 27: version, request id, domain, address, identity, mechanism, credentials...
    std::string status = "400", text = "key not in the allow-list", user;
    if (parts.size() >= 7 && parts[5].to_string() == "CURVE") {
        auto it = allow.find(parts[6].to_string());
        if (it != allow.end()) {
            status = "200";
            text = "OK";
            user = role_name(it->second);
        }
    } else {
        text = "CURVE required";
    }
    const std::string request_id = parts.size() >= 2 ? parts[1].to_string() : "";
    const std::vector<std::string> out = {"1.0", request_id, status, text, user, ""};
    try {
        for (std::size_t i = 0; i < out.size(); ++i)
            zap.send(zmq::buffer(out[i]),
                     i + 1 < out.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
    } catch (const zmq::error_t&) {
    }
}

void FrameServer::Impl::handle_message(const std::string& id, zmq::message_t& payload) {
    const json request = json::parse(payload.data<char>(), payload.data<char>() + payload.size(),
                                     nullptr, false);
    if (request.is_discarded() || !request.is_object()) {
        reply(id, "", nullptr, ErrorCode::BadRequest, "a request is a JSON object");
        return;
    }
    const json seq = request.contains("seq") ? request["seq"] : json(nullptr);
    auto type_it = request.find("type");
    if (type_it == request.end() || !type_it->is_string()) {
        reply(id, "", seq, ErrorCode::BadRequest, "a request needs \"type\": a string");
        return;
    }
    const std::string type = type_it->get<std::string>();
    if (!seq.is_null() && !seq.is_number_unsigned()) {
        reply(id, type, nullptr, ErrorCode::BadRequest, "\"seq\" must be a non-negative integer");
        return;
    }
    auto it = clients.find(id);
    if (type == "hello") {
        const auto version = request.find("protocol");
        if (version == request.end() || !version->is_number_integer() ||
            version->get<int>() != kProtocolVersion) {
            reply(id, type, seq, ErrorCode::VersionMismatch,
                  "this server speaks protocol " + std::to_string(kProtocolVersion));
            return;
        }
        if (it == clients.end()) {
            if (static_cast<int>(clients.size()) >= config.max_clients) {
                reply(id, type, seq, ErrorCode::TooManyClients,
                      "the server serves at most " + std::to_string(config.max_clients) +
                          " clients");
                return;
            }
            ClientState c;
            c.number = next_client_number++;
            if (curve) { // the role the ZAP handler gave this client's key
                const char* role = zmq_msg_gets(payload.handle(), "User-Id");
                c.may_steer = role && std::string(role) == role_name(Role::Steer);
            }
            it = clients.emplace(id, c).first;
            client_count = static_cast<int>(clients.size());
        }
        ClientState& c = it->second;
        c.last_seen = Clock::now();
        c.credit = true;
        // A (re)joining client gets the newest frame at once and counts nothing as dropped.
        c.last_frame = newest_id > 0 ? newest_id - 1 : 0;
        reply(id, type, seq, ErrorCode::Ok, "",
              {{"client", c.number},
               {"protocol", kProtocolVersion},
               {"may_steer", c.may_steer},
               {"heartbeat_s", config.heartbeat_s},
               {"timeout_s", config.client_timeout_s},
               {"max_message_bytes", config.max_message_bytes}});
        offer_frame(id, c);
        return;
    }
    if (it == clients.end()) {
        reply(id, type, seq, ErrorCode::HelloFirst,
              "unknown client (new, timed out or the server restarted): send hello");
        return;
    }
    it->second.last_seen = Clock::now();
    handle_request(id, it->second, type, request, seq);
}

void FrameServer::Impl::handle_request(const std::string& id, ClientState& client,
                                       const std::string& type, const json& request,
                                       const json& seq) {
    const bool steerer = lease_holder == id;
    auto need_lease = [&]() {
        if (steerer) return true;
        if (!client.may_steer) {
            reply(id, type, seq, ErrorCode::Forbidden,
                  "this client's key may only watch: '" + type + "' is refused");
            return false;
        }
        reply(id, type, seq, ErrorCode::NotSteerer,
              "'" + type + "' needs the steering lease (send acquire)");
        return false;
    };
    auto need_target = [&]() {
        if (target) return true;
        reply(id, type, seq, ErrorCode::TargetFailed, "this server has no renderer to steer");
        return false;
    };
    if (type == "ready") {
        client.credit = true;
        offer_frame(id, client);
    } else if (type == "ping") {
        reply(id, type, seq, ErrorCode::Ok);
    } else if (type == "bye") {
        reply(id, type, seq, ErrorCode::Ok);
        forget(id);
    } else if (type == "acquire") {
        if (!client.may_steer) {
            reply(id, type, seq, ErrorCode::Forbidden, "this client's key may only watch");
        } else if (!lease_holder.empty() && !steerer) {
            reply(id, type, seq, ErrorCode::LeaseTaken,
                  "the steering lease is held by client " +
                      std::to_string(clients.at(lease_holder).number));
        } else {
            lease_holder = id;
            std::lock_guard<std::mutex> lock(state_mutex);
            stats.lease_held = true;
            reply(id, type, seq, ErrorCode::Ok);
        }
    } else if (type == "release") {
        if (steerer) {
            lease_holder.clear();
            std::lock_guard<std::mutex> lock(state_mutex);
            stats.lease_held = false;
        }
        reply(id, type, seq, ErrorCode::Ok);
    } else if (type == "set") {
        if (!need_lease() || !need_target()) return;
        const auto params = request.find("params");
        if (params == request.end()) {
            reply(id, type, seq, ErrorCode::BadRequest, "set needs \"params\": an object");
            return;
        }
        ViewState current = this->view_copy();
        const Camera& camera = newest ? newest->view.camera : current.camera;
        SetResult r = apply_set(current, camera, *params, target->attributes());
        if (r.error != ErrorCode::Ok) {
            reply(id, type, seq, r.error, r.message);
            return;
        }
        Request req{Request::Kind::Set, view_seq_copy() + 1, r.view, r.changed};
        Reply answer = target->apply(req);
        if (answer.error != ErrorCode::Ok) {
            reply(id, type, seq, ErrorCode::TargetFailed, answer.message, answer.data);
            return;
        }
        {
            std::lock_guard<std::mutex> lock(state_mutex);
            view = r.view;
            view_seq = req.view_seq;
        }
        answer.data["view_seq"] = req.view_seq;
        answer.data["changed"] = r.changed;
        reply(id, type, seq, ErrorCode::Ok, "", answer.data);
    } else if (type == "pause_view" || type == "resume_view" || type == "snapshot") {
        if (!need_lease() || !need_target()) return;
        const Request::Kind kind = type == "pause_view"    ? Request::Kind::PauseView
                                   : type == "resume_view" ? Request::Kind::ResumeView
                                                           : Request::Kind::Snapshot;
        Request req{kind, view_seq_copy(), view_copy(), {}};
        Reply answer = target->apply(req);
        if (answer.error != ErrorCode::Ok) {
            reply(id, type, seq, ErrorCode::TargetFailed, answer.message, answer.data);
            return;
        }
        answer.data["view_seq"] = req.view_seq;
        reply(id, type, seq, ErrorCode::Ok, "", answer.data);
        if (kind == Request::Kind::Snapshot) {
            if (!client.snapshot_view_seq) ++snapshots_waiting;
            client.snapshot_view_seq = req.view_seq;
            // A renderer that answers "renders": true makes a frame for it (with depth).
            client.snapshot_after = answer.data.value("renders", false) ? newest_id : 0;
            client.snapshot_seq = seq;
            offer_snapshot(id, client);
        }
    } else if (type == "list") {
        const std::vector<std::string> attributes =
            target ? target->attributes() : std::vector<std::string>{};
        json solver = json::array();
        {
            std::lock_guard<std::mutex> lock(state_mutex);
            for (const auto& p : config.solver_parameters)
                solver.push_back({{"name", p.name},
                                  {"type", "number"},
                                  {"min", p.min},
                                  {"max", p.max},
                                  {"value", p.value},
                                  {"description", p.description}});
        }
        reply(id, type, seq, ErrorCode::Ok, "",
              {{"params", describe_parameters(view_copy(), attributes)},
               {"attributes", attributes},
               {"solver_parameters", solver},
               {"solver_commands", {"pause", "resume", "stop", "set"}},
               {"view_seq", view_seq_copy()}});
    } else if (type == "stats") {
        const ServerStats s = [&] {
            std::lock_guard<std::mutex> lock(state_mutex);
            return stats;
        }();
        json per_client = json::array();
        for (const auto& [cid, c] : clients)
            per_client.push_back({{"client", c.number},
                                  {"steering", cid == lease_holder},
                                  {"sent", c.sent},
                                  {"dropped", c.dropped}});
        reply(id, type, seq, ErrorCode::Ok, "",
              {{"published", s.published},
               {"mailbox_replaced", s.mailbox_replaced},
               {"rejected", s.rejected},
               {"frames_sent", s.frames_sent},
               {"frames_dropped", s.frames_dropped},
               {"encodes", s.encodes},
               {"encode_s_last", s.encode_s_last},
               {"requests", s.requests},
               {"errors", s.errors},
               {"replies_dropped", s.replies_dropped},
               {"clients", per_client},
               {"frame_id", newest_id},
               {"view_seq", view_seq_copy()},
               {"engine", target ? target->stats() : json::object()}});
    } else if (type == "solver") {
        if (!need_lease()) return;
        const auto command = request.find("command");
        if (command == request.end() || !command->is_string()) {
            reply(id, type, seq, ErrorCode::BadRequest,
                  "solver needs \"command\": pause, resume, stop or set");
            return;
        }
        SolverCommand cmd;
        const std::string c = command->get<std::string>();
        if (c == "pause") {
            cmd.kind = SolverCommand::Kind::Pause;
        } else if (c == "resume") {
            cmd.kind = SolverCommand::Kind::Resume;
        } else if (c == "stop") {
            cmd.kind = SolverCommand::Kind::Stop;
        } else if (c == "set") {
            cmd.kind = SolverCommand::Kind::Set;
            const auto name = request.find("name");
            const auto value = request.find("value");
            if (name == request.end() || !name->is_string() || value == request.end() ||
                !value->is_number()) {
                reply(id, type, seq, ErrorCode::BadRequest,
                      "solver set needs \"name\": a string and \"value\": a number");
                return;
            }
            cmd.name = name->get<std::string>();
            cmd.value = value->get<double>();
            std::optional<SolverParameter> p;
            {
                std::lock_guard<std::mutex> lock(state_mutex);
                for (const auto& q : config.solver_parameters)
                    if (q.name == cmd.name) p = q;
            }
            if (!p) {
                reply(id, type, seq, ErrorCode::InvalidValue,
                      "the solver has no parameter '" + cmd.name + "'");
                return;
            }
            if (!(cmd.value >= p->min && cmd.value <= p->max)) {
                reply(id, type, seq, ErrorCode::InvalidValue,
                      cmd.name + ": " + std::to_string(cmd.value) + " is not in [" +
                          std::to_string(p->min) + ", " + std::to_string(p->max) + "]");
                return;
            }
        } else {
            reply(id, type, seq, ErrorCode::InvalidValue,
                  "unknown solver command '" + c + "' (pause, resume, stop, set)");
            return;
        }
        uint64_t queued_seq = 0;
        bool full = false;
        {
            std::lock_guard<std::mutex> lock(state_mutex);
            full = !queue_command(cmd);
            queued_seq = solver_seq;
        }
        if (!full && cmd.kind == SolverCommand::Kind::Pause) solver_paused_by = id;
        if (!full && cmd.kind != SolverCommand::Kind::Pause &&
            cmd.kind != SolverCommand::Kind::Set)
            solver_paused_by.clear();
        if (full)
            reply(id, type, seq, ErrorCode::QueueFull,
                  "the solver has not picked up its queued commands yet");
        else
            reply(id, type, seq, ErrorCode::Ok, "", {{"solver_seq", queued_seq}});
    } else {
        reply(id, type, seq, ErrorCode::UnknownRequest, "no request '" + type + "'");
    }
}

bool FrameServer::Impl::queue_command(SolverCommand cmd, bool always) {
    if (!always && solver_queue.size() >= config.solver_queue_capacity) return false;
    cmd.seq = ++solver_seq;
    solver_queue.push_back(cmd);
    return true;
}

void FrameServer::Impl::forget(const std::string& id) {
    if (lease_holder == id) {
        lease_holder.clear();
        std::lock_guard<std::mutex> lock(state_mutex);
        stats.lease_held = false;
    }
    if (solver_paused_by == id) {
        // A client that paused the solver and left (bye, timeout, crash) must not hold it
        // forever: its pause ends with it.
        solver_paused_by.clear();
        SolverCommand resume;
        resume.kind = SolverCommand::Kind::Resume;
        std::lock_guard<std::mutex> lock(state_mutex);
        queue_command(resume, true);
    }
    const auto it = clients.find(id);
    if (it != clients.end() && it->second.snapshot_view_seq) --snapshots_waiting;
    clients.erase(id);
    client_count = static_cast<int>(clients.size());
}

void FrameServer::Impl::expire_clients() {
    std::vector<std::string> gone;
    for (const auto& [id, c] : clients)
        if (seconds_since(c.last_seen) > config.client_timeout_s) gone.push_back(id);
    for (const auto& id : gone) forget(id);
}

FrameServer::FrameServer(ServerConfig config, SteeringTarget* target)
    : impl_(std::make_unique<Impl>(std::move(config), target)) {
    impl_->open_sockets();
    // From here on only the server thread touches the sockets.
    impl_->thread = std::thread([this] { impl_->run(); });
}

FrameServer::~FrameServer() {
    impl_->stopping = true;
    const uint64_t one = 1;
    if (::write(impl_->wake_fd, &one, sizeof one) < 0) { /* the poll timeout ends the loop */
    }
    if (impl_->thread.joinable()) impl_->thread.join();
    impl_->router.close();
    if (impl_->curve) impl_->zap.close();
    ::close(impl_->wake_fd);
}

const std::string& FrameServer::endpoint() const noexcept { return impl_->endpoint; }
const std::string& FrameServer::public_key() const noexcept { return impl_->public_key; }

void FrameServer::publish(Frame frame) noexcept {
    const std::size_t pixels = static_cast<std::size_t>(std::max(frame.width, 0)) *
                               static_cast<std::size_t>(std::max(frame.height, 0));
    if (pixels == 0 || frame.rgba.size() != 4 * pixels) {
        impl_->count(&ServerStats::rejected);
        return;
    }
    std::unique_ptr<Frame> box;
    try {
        box = std::make_unique<Frame>(std::move(frame));
    } catch (...) {
        impl_->count(&ServerStats::rejected);
        return;
    }
    bool replaced;
    {
        std::lock_guard<std::mutex> lock(impl_->mailbox_mutex);
        Impl& m = *impl_;
        if (m.mailbox && !m.mailbox->depth.empty() && !m.held && m.snapshots_waiting.load() > 0)
            m.held = std::move(m.mailbox); // a snapshot's frame survives a newer one
        replaced = static_cast<bool>(m.mailbox);
        m.mailbox.swap(box);
    }
    {
        std::lock_guard<std::mutex> lock(impl_->state_mutex);
        ++impl_->stats.published;
        if (replaced) ++impl_->stats.mailbox_replaced;
    }
    const uint64_t one = 1;
    // Non-blocking: EAGAIN only if the counter would overflow, and then a wake-up is pending.
    if (::write(impl_->wake_fd, &one, sizeof one) < 0) {
    }
    // `box` (a replaced frame) is freed here, on the caller's thread, outside every lock.
}

bool FrameServer::watched() const noexcept { return impl_->client_count.load() > 0; }

std::optional<SolverCommand> FrameServer::next_solver_command() {
    std::lock_guard<std::mutex> lock(impl_->state_mutex);
    if (impl_->solver_queue.empty()) return std::nullopt;
    SolverCommand c = impl_->solver_queue.front();
    impl_->solver_queue.pop_front();
    return c;
}

ViewState FrameServer::view() const {
    std::lock_guard<std::mutex> lock(impl_->state_mutex);
    return impl_->view;
}

uint64_t FrameServer::view_seq() const {
    std::lock_guard<std::mutex> lock(impl_->state_mutex);
    return impl_->view_seq;
}

ServerStats FrameServer::stats() const {
    std::lock_guard<std::mutex> lock(impl_->state_mutex);
    ServerStats s = impl_->stats;
    s.clients = impl_->client_count.load();
    return s;
}

void FrameServer::follow_view(const ViewState& view) {
    std::lock_guard<std::mutex> lock(impl_->state_mutex);
    if (impl_->view_seq == 0) impl_->view = view;
}

void FrameServer::declare_solver_parameter(const SolverParameter& parameter) {
    std::lock_guard<std::mutex> lock(impl_->state_mutex);
    for (auto& p : impl_->config.solver_parameters)
        if (p.name == parameter.name) {
            p = parameter;
            return;
        }
    impl_->config.solver_parameters.push_back(parameter);
}

} // namespace fluidray::server
