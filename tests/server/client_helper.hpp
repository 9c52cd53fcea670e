// tests/server/client_helper.hpp — a bare DEALER client for the server tests: send one JSON
// request, receive the next message with a bounded wait. Speaks the protocol by hand so that
// tests can also say what a real client never would.
#pragma once
#include "server/protocol.hpp"
#include <chrono>
#include <optional>
#include <string>
#include <vector>
#include <zmq.hpp>
#include <zmq_addon.hpp>

namespace fluidray::server::test {

struct Message {
    nlohmann::json header;
    std::vector<std::string> parts; // the parts after the header
};

struct CurveKeys {
    std::string server_public, client_public, client_secret;
};

class TestClient {
  public:
    TestClient(zmq::context_t& context, const std::string& endpoint,
               const CurveKeys* keys = nullptr)
        : socket_(context, zmq::socket_type::dealer) {
        socket_.set(zmq::sockopt::linger, 0);
        if (keys) {
            socket_.set(zmq::sockopt::curve_serverkey, keys->server_public);
            socket_.set(zmq::sockopt::curve_publickey, keys->client_public);
            socket_.set(zmq::sockopt::curve_secretkey, keys->client_secret);
        }
        socket_.connect(endpoint);
    }
    void send(const nlohmann::json& j) { send_raw(j.dump()); }
    void send_raw(const std::string& bytes) { socket_.send(zmq::buffer(bytes)); }
    void send_parts(const std::vector<std::string>& parts) {
        for (std::size_t i = 0; i < parts.size(); ++i)
            socket_.send(zmq::buffer(parts[i]), i + 1 < parts.size() ? zmq::send_flags::sndmore
                                                                     : zmq::send_flags::none);
    }
    // The next message within timeout_ms, or nothing.
    std::optional<Message> receive(int timeout_ms = 3000) {
        zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
        if (zmq::poll(&item, 1, std::chrono::milliseconds(timeout_ms)) <= 0) return std::nullopt;
        std::vector<zmq::message_t> parts;
        if (!zmq::recv_multipart(socket_, std::back_inserter(parts))) return std::nullopt;
        Message m;
        m.header = nlohmann::json::parse(parts.at(0).to_string());
        for (std::size_t i = 1; i < parts.size(); ++i) m.parts.push_back(parts[i].to_string());
        return m;
    }
    // The next message of `type` ("reply", "frame", "snapshot"), skipping others; bounded.
    std::optional<Message> receive_type(const std::string& type, int timeout_ms = 3000) {
        for (int i = 0; i < 100; ++i) {
            auto m = receive(timeout_ms);
            if (!m) return std::nullopt;
            if (m->header.value("type", "") == type) return m;
        }
        return std::nullopt;
    }
    // Sends a request and waits for its reply.
    std::optional<nlohmann::json> request(nlohmann::json j, int timeout_ms = 3000) {
        j["seq"] = ++seq_;
        send(j);
        for (int i = 0; i < 100; ++i) {
            auto m = receive_type("reply", timeout_ms);
            if (!m) return std::nullopt;
            if (m->header["seq"] == seq_) return m->header;
        }
        return std::nullopt;
    }
    std::optional<nlohmann::json> hello() {
        return request({{"type", "hello"}, {"protocol", kProtocolVersion}});
    }

  private:
    zmq::socket_t socket_;
    uint64_t seq_ = 0;
};

inline int code(const std::optional<nlohmann::json>& reply) {
    return reply ? reply->value("error", -1) : -2;
}

} // namespace fluidray::server::test
