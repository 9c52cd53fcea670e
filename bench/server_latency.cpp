// server_latency.cpp — what the frame server adds between a rendered image and a client on
// loopback: frames per second to one client and steering latency (set sent -> first frame
// that reflects it), per encoding, at 960x540 and 1920x1080. The "renderer" replays a rendered
// dam-break image (its render time is reported beside, not included), so the figures are the
// server's own: encode, copy, transport. Usage: bench_server_latency [--particles N]
// [--frames F] [--steers S] [--out FILE]
#include "render_common.hpp"
#include "server/frame_server.hpp"
#include <CLI/CLI.hpp>
#include <atomic>
#include <mutex>
#include <thread>
#include <zmq.hpp>
#include <zmq_addon.hpp>

namespace {

namespace srv = fluidray::server;
using nlohmann::json;

// Publishes the stored image with the newest requested view, as fast as it can.
class ReplayTarget : public srv::SteeringTarget {
  public:
    explicit ReplayTarget(const srv::ViewState& v) : view_(v) {}
    srv::Reply apply(const srv::Request& r) override {
        std::lock_guard<std::mutex> lock(mutex_);
        if (r.kind == srv::Request::Kind::Set) {
            view_ = r.view;
            seq_ = r.view_seq;
        }
        return {};
    }
    std::vector<std::string> attributes() override { return {}; }
    srv::Frame frame(const fluidray::Image& img) {
        srv::Frame f;
        {
            std::lock_guard<std::mutex> lock(mutex_);
            f.view = view_;
            f.view_seq = seq_;
        }
        f.width = img.width;
        f.height = img.height;
        f.rgba = img.rgba;
        return f;
    }

  private:
    std::mutex mutex_;
    srv::ViewState view_;
    uint64_t seq_ = 0;
};

struct Client {
    zmq::socket_t socket;
    uint64_t seq = 0;
    Client(zmq::context_t& ctx, const std::string& endpoint)
        : socket(ctx, zmq::socket_type::dealer) {
        socket.set(zmq::sockopt::linger, 0);
        socket.connect(endpoint);
    }
    void send(json j) {
        j["seq"] = ++seq;
        socket.send(zmq::buffer(j.dump()));
    }
    // Next message (bounded wait); header and payload size.
    bool next(json& header, std::size_t& bytes) {
        zmq::pollitem_t item{socket.handle(), 0, ZMQ_POLLIN, 0};
        if (zmq::poll(&item, 1, std::chrono::milliseconds(10000)) <= 0) return false;
        std::vector<zmq::message_t> parts;
        if (!zmq::recv_multipart(socket, std::back_inserter(parts))) return false;
        header = json::parse(parts[0].to_string());
        bytes = parts.size() > 1 ? parts[1].size() : 0;
        return true;
    }
    json reply_to(uint64_t want) {
        json h;
        std::size_t b;
        for (int i = 0; i < 100000 && next(h, b); ++i) {
            if (h["type"] == "frame") send({{"type", "ready"}});
            else if (h["type"] == "reply" && h["seq"] == want) return h;
        }
        return {};
    }
};

double median(std::vector<double> v) {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

json measure(const fluidray::Image& img, srv::Encoding encoding, int frames, int steers) {
    srv::ServerConfig config;
    config.endpoint = "tcp://127.0.0.1:*";
    config.view.width = img.width;
    config.view.height = img.height;
    config.view.encoding = encoding;
    ReplayTarget target(config.view);
    srv::FrameServer server(config, &target);
    std::atomic<bool> stop{false};
    std::thread publisher([&] {
        while (!stop) {
            server.publish(target.frame(img));
            std::this_thread::sleep_for(std::chrono::microseconds(200));
        }
    });
    zmq::context_t ctx;
    Client c(ctx, server.endpoint());
    c.send({{"type", "hello"}, {"protocol", srv::kProtocolVersion}});
    c.reply_to(c.seq);
    c.send({{"type", "acquire"}});
    c.reply_to(c.seq);

    // Throughput: one frame in flight, a ready after each.
    json h;
    std::size_t bytes = 0, total_bytes = 0;
    int got = 0;
    const double t0 = bench::wall_s();
    while (got < frames && c.next(h, bytes)) {
        if (h["type"] != "frame") continue;
        c.send({{"type", "ready"}});
        total_bytes += bytes;
        ++got;
    }
    const double stream_s = bench::wall_s() - t0;

    // Latency: alternate the JPEG quality (a change every frame reflects) and wait for it.
    std::vector<double> latencies;
    for (int i = 0; i < steers; ++i) {
        const double s0 = bench::wall_s();
        c.send({{"type", "set"}, {"params", {{"quality", i % 2 ? 80 : 79}}}});
        const json r = c.reply_to(c.seq);
        if (r.empty()) break;
        const uint64_t want = r["view_seq"];
        for (int k = 0; k < 1000 && c.next(h, bytes); ++k) {
            if (h["type"] != "frame") continue;
            c.send({{"type", "ready"}});
            if (h["view_seq"].get<uint64_t>() >= want) {
                latencies.push_back(1000.0 * (bench::wall_s() - s0));
                break;
            }
        }
    }
    stop = true;
    publisher.join();
    const srv::ServerStats s = server.stats();
    return {{"frames", got},
            {"fps", bench::ratio(got, stream_s)},
            {"bytes_mean", got ? double(total_bytes) / got : 0.0},
            {"latency_ms_median", median(latencies)},
            {"latencies_ms", latencies},
            {"encode_s_last", s.encode_s_last},
            {"mailbox_replaced", s.mailbox_replaced},
            {"published", s.published}};
}

} // namespace

int main(int argc, char** argv) {
    CLI::App app{"bench_server_latency"};
    std::size_t particles = 100000;
    int frames = 100, steers = 20;
    std::string out = bench::results_path("server_latency.json");
    app.add_option("--particles", particles);
    app.add_option("--frames", frames);
    app.add_option("--steers", steers);
    app.add_option("--out", out, "result file ('' = stdout only)");
    CLI11_PARSE(app, argc, argv);
    bench::Session session;
    const fluidray::SurfaceModel model = bench::dam_break_model(particles);
    fluidray::Scene scene(model);
    json sizes = json::array();
    for (const auto& [w, h] : {std::pair{960, 540}, std::pair{1920, 1080}}) {
        fluidray::RenderConfig rc;
        rc.width = w;
        rc.height = h;
        rc.colour_map = true;
        fluidray::RenderStats rs;
        const fluidray::Image img =
            fluidray::render(scene, bench::auto_camera(model, double(w) / h), rc, &rs);
        json enc = json::object();
        for (srv::Encoding e : {srv::Encoding::Jpeg, srv::Encoding::Png, srv::Encoding::Raw})
            enc[srv::encoding_name(e)] = measure(img, e, frames, steers);
        sizes.push_back({{"width", w}, {"height", h}, {"render_s", rs.render_s}, {"encodings", enc}});
    }
    const json result = {{"benchmark", "server_latency"},
                         {"particles", particles},
                         {"frames", frames},
                         {"steers", steers},
                         {"transport", "tcp loopback, one client, one frame in flight"},
                         {"jpeg_quality", "79/80 alternating"},
                         {"sizes", sizes},
                         {"machine", session.machine()}};
    return bench::emit(result, out) ? 0 : 1;
}
