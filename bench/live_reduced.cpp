// live_reduced.cpp — what the reduced frame after a steering change buys and costs. A steering
// client sends seeded orbit deltas to the in-situ engine's frame server (EngineLink, re-renders
// of the cached model, raw encoding); for each reduced_scale (1 = none, 2, 4), interleaved
// command by command in rotating order, it measures command -> first frame and command -> full
// frame, and the error of the reduced frame upsampled to full size against the full one (the error
// of JPEG q80 on the full frame beside it, for scale). Usage: bench_live_reduced [--particles N]
// [--commands N,...] [--size WxH]... [--scales 1,2,4] [--seed S] [--out FILE]
#include "bench_common.hpp"
#include "fluidray/generate.hpp"
#include "fluidray/insitu.hpp"
#include "server/encode.hpp"
#include "server/engine_link.hpp"
#include <CLI/CLI.hpp>
#include <cmath>
#include <mutex>
#include <random>
#include <thread>
#include <zmq.hpp>
#include <zmq_addon.hpp>

namespace {

namespace srv = fluidray::server;
using fluidray::Image;
using nlohmann::json;

double median(std::vector<double> v) {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

double maximum(const std::vector<double>& v) {
    return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end());
}

// The error of `approx` (same size as `ref`) against `ref`: mean |ΔRGB| / 255 and PSNR over
// RGB; `fluid` says per pixel whether approx classifies it as fluid (empty: not compared).
struct Error {
    double mae = 0, psnr_db = 0, class_diff = 0;
};

Error error_of(const Image& ref, const std::vector<uint8_t>& approx,
               const std::vector<uint8_t>& fluid) {
    double abs_sum = 0, sq_sum = 0;
    std::size_t differ = 0;
    const std::size_t n = std::size_t(ref.width) * ref.height;
    for (std::size_t i = 0; i < n; ++i) {
        for (int c = 0; c < 3; ++c) {
            const double d = double(ref.rgba[4 * i + c]) - double(approx[4 * i + c]);
            abs_sum += std::abs(d);
            sq_sum += d * d;
        }
        if (!fluid.empty()) differ += (std::isfinite(ref.depth[i]) != bool(fluid[i])) ? 1 : 0;
    }
    const double mse = sq_sum / double(3 * n);
    return {abs_sum / double(3 * n) / 255.0,
            mse > 0 ? 10.0 * std::log10(255.0 * 255.0 / mse) : 99.0, double(differ) / double(n)};
}

// `small` upsampled to w x h: nearest (each small pixel covers scale x scale pixels) or
// bilinear between small pixel centres. The fluid mask (finite depth) is upsampled the same
// way and thresholded at 1/2.
void upsample(const Image& small, int w, int h, bool bilinear, std::vector<uint8_t>& rgba,
              std::vector<uint8_t>& fluid) {
    rgba.assign(4 * std::size_t(w) * h, 255);
    fluid.assign(std::size_t(w) * h, 0);
    const double sx = double(small.width) / w, sy = double(small.height) / h;
    auto at = [&](int x, int y) { return std::size_t(y) * small.width + x; };
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const std::size_t o = std::size_t(y) * w + x;
            if (!bilinear) {
                const std::size_t s = at(std::min(int(x * sx), small.width - 1),
                                         std::min(int(y * sy), small.height - 1));
                for (int c = 0; c < 3; ++c)
                    rgba[4 * o + c] = small.rgba[4 * s + c];
                fluid[o] = std::isfinite(small.depth[s]);
                continue;
            }
            const double fx = std::clamp((x + 0.5) * sx - 0.5, 0.0, small.width - 1.0);
            const double fy = std::clamp((y + 0.5) * sy - 0.5, 0.0, small.height - 1.0);
            const int x0 = int(fx), y0 = int(fy);
            const int x1 = std::min(x0 + 1, small.width - 1),
                      y1 = std::min(y0 + 1, small.height - 1);
            const double ax = fx - x0, ay = fy - y0;
            const std::size_t s[4] = {at(x0, y0), at(x1, y0), at(x0, y1), at(x1, y1)};
            const double wt[4] = {(1 - ax) * (1 - ay), ax * (1 - ay), (1 - ax) * ay, ax * ay};
            double m = 0;
            for (int k = 0; k < 4; ++k)
                m += wt[k] * (std::isfinite(small.depth[s[k]]) ? 1 : 0);
            fluid[o] = m >= 0.5;
            for (int c = 0; c < 3; ++c) {
                double v = 0;
                for (int k = 0; k < 4; ++k)
                    v += wt[k] * small.rgba[4 * s[k] + c];
                rgba[4 * o + c] = uint8_t(std::lround(v));
            }
        }
}

// A steering client (DEALER) speaking the protocol by hand: hello, acquire, set, ready.
class Steerer {
  public:
    Steerer(zmq::context_t& ctx, const std::string& endpoint)
        : socket_(ctx, zmq::socket_type::dealer) {
        socket_.set(zmq::sockopt::linger, 0);
        socket_.connect(endpoint);
    }
    uint64_t send(json j) {
        j["seq"] = ++seq_;
        socket_.send(zmq::buffer(j.dump()));
        return seq_;
    }
    // The next message within 30 s (a full 1920x1080 render on a loaded machine), or false.
    bool next(json& header, std::string& payload) {
        zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
        if (zmq::poll(&item, 1, std::chrono::milliseconds(30000)) <= 0) return false;
        std::vector<zmq::message_t> parts;
        if (!zmq::recv_multipart(socket_, std::back_inserter(parts))) return false;
        header = json::parse(parts.at(0).to_string());
        payload = parts.size() > 1 ? parts[1].to_string() : std::string();
        return true;
    }
    // Sends a request and returns its reply; frames meanwhile are acknowledged and dropped.
    json request(const json& j) {
        const uint64_t want = send(j);
        json h;
        std::string p;
        for (int i = 0; i < 1000 && next(h, p); ++i) {
            if (h["type"] == "frame")
                send({{"type", "ready"}});
            else if (h["type"] == "reply" && h["seq"] == want)
                return h;
        }
        throw std::runtime_error("no reply to " + j.dump());
    }

  private:
    zmq::socket_t socket_;
    uint64_t seq_ = 0;
};

// The images the engine published for the current command (from its sink, with depth).
struct Captured {
    std::mutex mutex;
    Image reduced, full;
    int reduced_count = 0, full_count = 0;
};

// One engine + frame server + steering client, rendering with one reduced_scale.
class Setup {
  public:
    Setup(const fluidray::ParticleData& data, int width, int height, int scale)
        : link_(view_state(width, height)), server_(server_config(width, height), &link_),
          engine_(-1), ctx_(), client_(ctx_, server_.endpoint()), scale_(scale) {
        link_.attach(&server_);
        engine_.set_sink([this](const fluidray::PublishedFrame& p) {
            if (!p.rerender) return;
            std::lock_guard<std::mutex> lock(captured_.mutex);
            (p.reduced ? captured_.reduced : captured_.full) = *p.image;
            ++(p.reduced ? captured_.reduced_count : captured_.full_count);
        });
        engine_.set_live(&link_, scale);
        if (client_.request({{"type", "hello"}, {"protocol", srv::kProtocolVersion}})["error"] != 0)
            throw std::runtime_error("hello refused");
        for (int i = 0; i < 500 && !server_.watched(); ++i) // the hello is handled on its thread
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
        fluidray::EngineSettings settings; // nothing written: frames are for the watcher
        settings.view = srv::to_engine_view(view_state(width, height));
        const double c0 = bench::process_cpu_s();
        engine_.execute(
            [&] {
                fluidray::FrameInput in;
                in.particles = data.frame();
                return in;
            },
            settings);
        preprocess_cpu_s_ = bench::process_cpu_s() - c0;
        json h;
        std::string p;
        for (int i = 0; i < 100 && client_.next(h, p); ++i) // the solver frame
            if (h["type"] == "frame") {
                preprocess_s_ = h["timings"]["preprocess_s"];
                client_.send({{"type", "ready"}});
                break;
            }
        if (client_.request({{"type", "acquire"}})["error"] != 0)
            throw std::runtime_error("acquire refused");
    }
    ~Setup() { engine_.set_live(nullptr); }

    struct Round {
        double first_ms = 0, full_ms = 0, cpu_s = 0;
        double reduced_render_s = 0, full_render_s = 0;
        bool reduced_received = false; // false: the server replaced it by the full frame
        bool raw_matches = false;      // the raw payload is the published image, byte for byte
        Image reduced, full;
    };
    // One orbit delta; waits for the full frame that reflects it.
    Round orbit(double azimuth, double elevation) {
        {
            std::lock_guard<std::mutex> lock(captured_.mutex);
            captured_.reduced_count = captured_.full_count = 0;
        }
        Round r;
        const double w0 = bench::wall_s(), c0 = bench::process_cpu_s();
        const uint64_t seq =
            client_.send({{"type", "set"}, {"params", {{"orbit", {azimuth, elevation}}}}});
        uint64_t want = UINT64_MAX;
        json h;
        std::string payload;
        std::vector<std::pair<json, double>> frames; // before the reply may say which count
        for (int i = 0; i < 1000 && client_.next(h, payload); ++i) {
            const double t = bench::wall_s();
            if (h["type"] == "reply" && h["seq"] == seq) {
                if (h["error"] != 0) throw std::runtime_error("set refused: " + h.dump());
                want = h["view_seq"];
            } else if (h["type"] == "frame") {
                client_.send({{"type", "ready"}});
                frames.push_back({h, t});
                if (!h["reduced"].get<bool>()) last_payload_ = std::move(payload);
            }
            if (want != UINT64_MAX && !frames.empty() &&
                frames.back().first["view_seq"].get<uint64_t>() >= want &&
                !frames.back().first["reduced"].get<bool>())
                break;
        }
        r.cpu_s = bench::process_cpu_s() - c0;
        bool first = true;
        for (const auto& [fh, t] : frames) {
            if (fh["view_seq"].get<uint64_t>() < want) continue;
            const double ms = 1000.0 * (t - w0);
            if (first) r.first_ms = ms;
            first = false;
            if (fh["reduced"].get<bool>()) {
                r.reduced_received = true;
                r.reduced_render_s = fh["timings"]["render_s"];
            } else {
                r.full_ms = ms;
                r.full_render_s = fh["timings"]["render_s"];
            }
        }
        if (first || r.full_ms == 0) throw std::runtime_error("no full frame for an orbit");
        std::lock_guard<std::mutex> lock(captured_.mutex);
        if (captured_.full_count != 1 || captured_.reduced_count != (scale_ > 1 ? 1 : 0))
            throw std::runtime_error("unexpected re-renders for one orbit");
        r.full = captured_.full;
        r.reduced = captured_.reduced;
        r.raw_matches = last_payload_.size() == r.full.rgba.size() &&
                        std::equal(r.full.rgba.begin(), r.full.rgba.end(),
                                   reinterpret_cast<const uint8_t*>(last_payload_.data()));
        return r;
    }
    double preprocess_s() const { return preprocess_s_; }
    double preprocess_cpu_s() const { return preprocess_cpu_s_; }

  private:
    static srv::ViewState view_state(int width, int height) {
        srv::ViewState v;
        v.width = width;
        v.height = height;
        v.color_by = "speed";
        v.encoding = srv::Encoding::Raw;
        return v;
    }
    static srv::ServerConfig server_config(int width, int height) {
        srv::ServerConfig c;
        c.endpoint = "tcp://127.0.0.1:*";
        c.view = view_state(width, height);
        c.max_message_bytes = 1 << 20;
        c.client_timeout_s = 120; // a 1920x1080 round on a loaded machine must not lose the lease
        return c;
    }

    srv::EngineLink link_;
    srv::FrameServer server_;
    fluidray::InSituEngine engine_;
    zmq::context_t ctx_;
    Steerer client_;
    int scale_;
    Captured captured_;
    std::string last_payload_;
    double preprocess_s_ = 0, preprocess_cpu_s_ = 0;
};

json stats_json(const std::vector<double>& v) {
    return {{"median", median(v)}, {"max", maximum(v)}, {"values", v}};
}

json measure_size(const fluidray::ParticleData& data, int w, int h, const std::vector<int>& scales,
                  int commands, uint64_t seed) {
    std::vector<std::unique_ptr<Setup>> setups;
    for (int s : scales)
        setups.push_back(std::make_unique<Setup>(data, w, h, s));
    struct Acc {
        std::vector<double> first_ms, full_ms, cpu_s, reduced_render_s, full_render_s;
        std::vector<double> mae_nearest, psnr_nearest, class_nearest;
        std::vector<double> mae_bilinear, psnr_bilinear, class_bilinear;
        int reduced_received = 0, raw_matches = 0, full_identical_to_scale1 = 0;
    };
    std::vector<Acc> acc(scales.size());
    std::vector<double> jpeg_mae, jpeg_psnr, jpeg_bytes;
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> az(-20.0, 20.0), el(-8.0, 8.0);
    std::vector<uint8_t> up, fluid;
    for (int i = 0; i < commands; ++i) {
        const double a = az(rng), e = el(rng);
        // Each delta starts with the next scale (A B C, B C A, ...): no scale is always first.
        std::vector<Setup::Round> rounds(setups.size());
        for (std::size_t j = 0; j < setups.size(); ++j) {
            const std::size_t k = (i + j) % setups.size();
            rounds[k] = setups[k]->orbit(a, e);
        }
        const Image& reference = rounds[0].full; // every setup rendered the same view
        for (std::size_t k = 0; k < setups.size(); ++k) {
            const Setup::Round& r = rounds[k];
            Acc& q = acc[k];
            q.first_ms.push_back(r.first_ms);
            q.full_ms.push_back(r.full_ms);
            q.cpu_s.push_back(r.cpu_s);
            q.full_render_s.push_back(r.full_render_s);
            q.reduced_received += r.reduced_received;
            q.raw_matches += r.raw_matches;
            q.full_identical_to_scale1 += r.full.rgba == reference.rgba;
            if (scales[k] > 1) {
                if (r.reduced_received) q.reduced_render_s.push_back(r.reduced_render_s);
                for (const bool bilinear : {false, true}) {
                    upsample(r.reduced, w, h, bilinear, up, fluid);
                    const Error err = error_of(r.full, up, fluid);
                    (bilinear ? q.mae_bilinear : q.mae_nearest).push_back(err.mae);
                    (bilinear ? q.psnr_bilinear : q.psnr_nearest).push_back(err.psnr_db);
                    (bilinear ? q.class_bilinear : q.class_nearest).push_back(err.class_diff);
                }
            }
            if (k == 0) {
                const auto enc = srv::encode(r.full.rgba.data(), w, h, srv::Encoding::Jpeg, 80);
                int dw = 0, dh = 0;
                const Error err = error_of(r.full, srv::decode_jpeg(enc, dw, dh), {});
                jpeg_mae.push_back(err.mae);
                jpeg_psnr.push_back(err.psnr_db);
                jpeg_bytes.push_back(double(enc.size()));
            }
        }
    }
    json per_scale = json::array();
    const double full1 = median(acc[0].full_ms);
    for (std::size_t k = 0; k < scales.size(); ++k) {
        const Acc& q = acc[k];
        json s = {{"reduced_scale", scales[k]},
                  {"preprocess_s", setups[k]->preprocess_s()},
                  {"latency_first_ms", stats_json(q.first_ms)},
                  {"latency_full_ms", stats_json(q.full_ms)},
                  {"round_cpu_s", stats_json(q.cpu_s)},
                  {"full_render_s", stats_json(q.full_render_s)},
                  {"first_over_full_scale1", bench::ratio(median(q.first_ms), full1)},
                  {"full_over_full_scale1", bench::ratio(median(q.full_ms), full1)},
                  {"reduced_received", q.reduced_received},
                  {"raw_payload_matches_image", q.raw_matches},
                  {"full_identical_to_first_scale", q.full_identical_to_scale1}};
        if (scales[k] > 1) {
            s["reduced_width"] = w / scales[k];
            s["reduced_height"] = h / scales[k];
            s["reduced_render_s"] = stats_json(q.reduced_render_s);
            s["error_nearest"] = {{"mae_rgb", stats_json(q.mae_nearest)},
                                  {"psnr_db", stats_json(q.psnr_nearest)},
                                  {"class_diff_fraction", stats_json(q.class_nearest)}};
            s["error_bilinear"] = {{"mae_rgb", stats_json(q.mae_bilinear)},
                                   {"psnr_db", stats_json(q.psnr_bilinear)},
                                   {"class_diff_fraction", stats_json(q.class_bilinear)}};
        }
        per_scale.push_back(s);
    }
    return {{"width", w},
            {"height", h},
            {"commands", commands},
            {"scales", per_scale},
            {"jpeg_q80_full",
             {{"mae_rgb", stats_json(jpeg_mae)},
              {"psnr_db", stats_json(jpeg_psnr)},
              {"bytes", stats_json(jpeg_bytes)}}}};
}

std::vector<int> int_list(const std::string& s) {
    std::vector<int> out;
    std::size_t pos = 0;
    while (pos <= s.size()) {
        const std::size_t comma = std::min(s.find(',', pos), s.size());
        out.push_back(std::stoi(s.substr(pos, comma - pos)));
        pos = comma + 1;
    }
    return out;
}

} // namespace

int main(int argc, char** argv) {
    return bench::guarded("bench_live_reduced", [&] {
        CLI::App app{"bench_live_reduced"};
        std::size_t particles = 100000;
        std::string commands = "30", scales = "1,2,4";
        std::vector<std::string> sizes = {"960x540"};
        uint64_t seed = 1;
        std::string out = bench::results_path("live_reduced.json");
        app.add_option("--particles", particles);
        app.add_option("--commands", commands, "orbit deltas per size, comma-separated");
        app.add_option("--size", sizes, "WxH, repeatable");
        app.add_option("--scales", scales, "reduced_scale values, the first is the reference");
        app.add_option("--seed", seed, "seed of the orbit deltas");
        app.add_option("--out", out, "result file ('' = stdout only)");
        CLI11_PARSE(app, argc, argv);
        bench::Session session;
        const std::vector<int> counts = int_list(commands), sc = int_list(scales);
        const fluidray::ParticleData data = fluidray::generate_dam_break(particles, 1);
        json results = json::array();
        for (std::size_t i = 0; i < sizes.size(); ++i) {
            const auto x = sizes[i].find('x');
            const int w = std::stoi(sizes[i].substr(0, x)), h = std::stoi(sizes[i].substr(x + 1));
            results.push_back(
                measure_size(data, w, h, sc, counts[std::min(i, counts.size() - 1)], seed + i));
        }
        const json result = {{"benchmark", "live_reduced"},
                             {"particles", particles},
                             {"particles_generated", data.count()},
                             {"seed", seed},
                             {"mode", "opaque, colour-mapped speed"},
                             {"orbit_deltas", "azimuth U(-20, 20), elevation U(-8, 8) degrees"},
                             {"transport", "tcp loopback, raw encoding, one steering client"},
                             {"sizes", results},
                             {"machine", session.machine()}};
        return bench::emit(result, out) ? 0 : 1;
    });
}
