// client/client.cpp — one client session as an event loop over a DEALER socket: hello, the
// steering lease and the --set requests, then frames with one credit at a time, pings while
// idle, and a fresh hello when the server has forgotten us (timeout or restart).
#include "client/client.hpp"
#include "server/curve.hpp"
#include "server/encode.hpp"
#include "server/protocol.hpp"
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <stdexcept>
#include <utility>
#include <zmq.hpp>
#include <zmq_addon.hpp>

namespace fluidray::client {

namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;
namespace srv = fluidray::server;

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// A failure that ends the session with one line and exit code 1.
struct Failure {
    std::string message;
};

struct SetRequest {
    std::string key, value;
    Clock::time_point sent;
    std::optional<uint64_t> view_seq;  // from the reply
    std::optional<double> latency_s;   // sent -> first frame reflecting it (reduced or full)
    std::optional<double> full_latency_s; // sent -> first full-size frame reflecting it
};

class Session {
  public:
    explicit Session(const Options& o) : o_(o), socket_(context_, zmq::socket_type::dealer) {
        socket_.set(zmq::sockopt::linger, 200); // let the bye out
        if (!o.server_key_file.empty() || !o.key_file.empty()) {
            if (o.server_key_file.empty() || o.key_file.empty())
                throw Failure{"CURVE needs both --server-key and --key"};
            const std::string secret = srv::read_key_file(o.key_file);
            socket_.set(zmq::sockopt::curve_serverkey, srv::read_key_file(o.server_key_file));
            socket_.set(zmq::sockopt::curve_publickey, srv::public_key_of(secret));
            socket_.set(zmq::sockopt::curve_secretkey, secret);
        }
        for (const std::string& s : o.sets) {
            const auto eq = s.find('=');
            if (eq == std::string::npos || eq == 0)
                throw Failure{"--set '" + s + "': expected KEY=VALUE"};
            sets_.push_back({s.substr(0, eq), s.substr(eq + 1), {}, {}, {}});
        }
        try {
            socket_.connect(o.endpoint);
        } catch (const zmq::error_t& e) {
            throw Failure{"cannot connect to '" + o.endpoint + "': " + e.what()};
        }
    }

    int run() {
        start_ = Clock::now();
        send_hello();
        last_progress_ = Clock::now();
        while (counted_ < o_.frames) {
            if (since(last_progress_) > o_.timeout_s) throw Failure{timeout_message()};
            if (since(last_sent_) > heartbeat_s_) send({{"type", "ping"}});
            std::vector<zmq::message_t> parts;
            if (!receive(parts, std::min(heartbeat_s_, o_.timeout_s))) continue;
            const json header = json::parse(parts[0].to_string(), nullptr, false);
            if (!header.is_object()) continue;
            const std::string type = header.value("type", "");
            if (type == "reply") on_reply(header);
            else if (type == "frame") on_frame(header, parts);
        }
        write_stats();
        return 0;
    }

    // A bye also on failure, so that a refused or timed-out client frees its lease at once.
    ~Session() {
        try {
            if (welcomed_) send({{"type", "bye"}});
        } catch (const zmq::error_t&) {
        }
    }

  private:
    void send(json j) {
        j["seq"] = ++seq_;
        const std::string text = j.dump();
        socket_.send(zmq::buffer(text), zmq::send_flags::dontwait);
        last_sent_ = Clock::now();
        kinds_[seq_] = j["type"].get<std::string>();
    }

    void send_hello() {
        welcomed_ = false;
        send({{"type", "hello"}, {"protocol", srv::kProtocolVersion}, {"client", "fluidray-client"}});
    }

    bool receive(std::vector<zmq::message_t>& parts, double wait_s) {
        zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
        const auto ms = std::chrono::milliseconds(static_cast<long>(wait_s * 1000) + 1);
        if (zmq::poll(&item, 1, ms) <= 0) return false;
        return zmq::recv_multipart(socket_, std::back_inserter(parts)).has_value() &&
               !parts.empty();
    }

    void on_reply(const json& r) {
        const uint64_t seq = r.value("seq", json(0)).is_number_unsigned() ? r["seq"].get<uint64_t>()
                                                                           : 0;
        const std::string kind = kinds_.count(seq) ? kinds_[seq] : r.value("request", "");
        const int error = r.value("error", -1);
        if (error == static_cast<int>(srv::ErrorCode::HelloFirst)) {
            // The server forgot us (timeout or restart): join again, steer again.
            if (welcomed_) send_hello();
            return;
        }
        if (error != 0) {
            if (kind == "hello" || kind == "acquire" || kind == "set")
                throw Failure{"refused by " + o_.endpoint + " (" + kind + "): " +
                              r.value("message", std::string("error ") + std::to_string(error))};
            return;
        }
        last_progress_ = Clock::now();
        if (kind == "hello") {
            welcomed_ = true;
            heartbeat_s_ = std::max(0.05, r.value("heartbeat_s", 1.0));
            if (!sets_.empty()) send({{"type", "acquire"}});
        } else if (kind == "acquire") {
            for (std::size_t i = 0; i < sets_.size(); ++i) {
                if (sets_[i].view_seq) continue; // already applied before a reconnect
                send({{"type", "set"}, {"params", {{sets_[i].key, sets_[i].value}}}});
                sets_[i].sent = last_sent_;
                set_of_seq_[seq_] = i;
            }
        } else if (kind == "set" && set_of_seq_.count(seq)) {
            sets_[set_of_seq_[seq]].view_seq = r.value("view_seq", uint64_t(0));
        }
    }

    // Frames count once every --set is acknowledged and reflected (view_seq at least its own).
    // A reduced frame (the fast preview after a change) gives the latency but is neither
    // counted nor written: the full-size frame of the same view follows.
    void on_frame(const json& h, std::vector<zmq::message_t>& parts) {
        send({{"type", "ready"}});
        const auto now = Clock::now();
        last_progress_ = now;
        const uint64_t view_seq = h.value("view_seq", uint64_t(0));
        const bool reduced = h.value("reduced", false);
        bool all_reflected = true;
        for (SetRequest& s : sets_) {
            if (!s.view_seq) {
                all_reflected = false;
                continue;
            }
            if (view_seq >= *s.view_seq) {
                const double since = std::chrono::duration<double>(now - s.sent).count();
                if (!s.latency_s) s.latency_s = since;
                if (!reduced && !s.full_latency_s) s.full_latency_s = since;
            } else {
                all_reflected = false;
            }
        }
        if (!all_reflected || parts.size() < 2) return;
        if (reduced) {
            ++reduced_;
            return;
        }
        if (counted_ == 0) first_frame_ = now;
        last_frame_ = now;
        ++counted_;
        bytes_ += parts[1].size();
        dropped_ = h.value("dropped", uint64_t(0));
        if (!o_.out_dir.empty()) write_frame(h, parts[1]);
        if (!o_.quiet)
            std::printf("frame %llu step %llu %dx%d %s %zu bytes\n",
                        static_cast<unsigned long long>(h.value("frame_id", uint64_t(0))),
                        static_cast<unsigned long long>(h.value("step", uint64_t(0))),
                        h.value("width", 0), h.value("height", 0),
                        h.value("encoding", std::string("?")).c_str(), parts[1].size());
        std::fflush(stdout); // a line per frame, also into a pipe
    }

    void write_frame(const json& h, const zmq::message_t& image) {
        namespace fs = std::filesystem;
        std::error_code ec;
        fs::create_directories(o_.out_dir, ec);
        const std::string encoding = h.value("encoding", "");
        std::vector<uint8_t> bytes(image.data<uint8_t>(), image.data<uint8_t>() + image.size());
        if (encoding == "raw") { // written as PNG so that every file is an image
            const int w = h.value("width", 0), hh = h.value("height", 0);
            if (bytes.size() != 4ull * w * hh) throw Failure{"raw frame of the wrong size"};
            bytes = srv::encode(bytes.data(), w, hh, srv::Encoding::Png, 100);
        }
        char name[96];
        std::snprintf(name, sizeof name, "step_%06llu_frame_%06llu.%s",
                      static_cast<unsigned long long>(h.value("step", uint64_t(0))),
                      static_cast<unsigned long long>(h.value("frame_id", uint64_t(0))),
                      encoding == "jpeg" ? "jpg" : "png");
        const fs::path path = fs::path(o_.out_dir) / name;
        std::ofstream f(path, std::ios::binary);
        f.write(reinterpret_cast<const char*>(bytes.data()),
                static_cast<std::streamsize>(bytes.size()));
        if (!f) throw Failure{"cannot write " + path.string()};
    }

    std::string timeout_message() const {
        char s[64];
        std::snprintf(s, sizeof s, "%g", o_.timeout_s);
        if (!welcomed_) return "no answer from " + o_.endpoint + " within " + s + " s";
        return "received " + std::to_string(counted_) + " of " + std::to_string(o_.frames) +
               " frames from " + o_.endpoint + " (none within " + s + " s)";
    }

    // Median of the latencies in ms (null when none), and the sorted list.
    static std::pair<json, std::vector<double>>
    latencies_ms(const std::vector<SetRequest>& sets, std::optional<double> SetRequest::*which) {
        std::vector<double> ms;
        for (const SetRequest& s : sets)
            if (s.*which) ms.push_back(*(s.*which) * 1000.0);
        json median = nullptr;
        if (!ms.empty()) {
            std::sort(ms.begin(), ms.end());
            const std::size_t n = ms.size();
            median = n % 2 ? ms[n / 2] : 0.5 * (ms[n / 2 - 1] + ms[n / 2]);
        }
        return {median, ms};
    }

    void write_stats() const {
        if (o_.stats_file.empty()) return;
        const auto [median, latencies] = latencies_ms(sets_, &SetRequest::latency_s);
        const json full_median = latencies_ms(sets_, &SetRequest::full_latency_s).first;
        const double span = std::chrono::duration<double>(last_frame_ - first_frame_).count();
        const json stats = {
            {"endpoint", o_.endpoint},
            {"frames", counted_},
            {"fps", counted_ > 1 && span > 0 ? (counted_ - 1) / span : 0.0},
            {"latency_ms_median", median},
            {"latencies_ms", latencies},
            {"full_latency_ms_median", full_median},
            {"reduced_frames", reduced_},
            {"bytes_mean", counted_ ? static_cast<double>(bytes_) / counted_ : 0.0},
            {"first_frame_s", std::chrono::duration<double>(first_frame_ - start_).count()},
            {"dropped", dropped_}};
        std::ofstream f(o_.stats_file);
        f << stats.dump(2) << "\n";
        if (!f) throw Failure{"cannot write " + o_.stats_file};
    }

    const Options& o_;
    zmq::context_t context_{1};
    zmq::socket_t socket_;
    std::vector<SetRequest> sets_;
    std::map<uint64_t, std::string> kinds_; // request type by seq
    std::map<uint64_t, std::size_t> set_of_seq_;
    uint64_t seq_ = 0;
    bool welcomed_ = false;
    double heartbeat_s_ = 1.0;
    int counted_ = 0;
    uint64_t bytes_ = 0, dropped_ = 0, reduced_ = 0;
    Clock::time_point start_, first_frame_, last_frame_, last_sent_, last_progress_;
};

} // namespace

int run(const Options& options) {
    try {
        Session session(options);
        return session.run();
    } catch (const Failure& f) {
        std::fprintf(stderr, "fluidray-client: %s\n", f.message.c_str());
    } catch (const std::exception& e) {
        std::fprintf(stderr, "fluidray-client: %s\n", e.what());
    }
    return 1;
}

} // namespace fluidray::client
