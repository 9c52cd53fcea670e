// tests/server/test_security.cpp — hostile and broken input (random bytes on the port,
// oversized and multi-part messages, wrong JSON types, unknown requests) leaves the server
// serving; CURVE with an allow-list; construction errors are ServerError.
#include "client_helper.hpp"
#include "fake_target.hpp"
#include "server/curve.hpp"
#include "server/frame_server.hpp"
#include <algorithm>
#include <arpa/inet.h>
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <netinet/in.h>
#include <random>
#include <sys/socket.h>
#include <thread>
#include <unistd.h>

using namespace fluidray::server;
using namespace fluidray::server::test;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

ServerConfig loopback_config() {
    ServerConfig c;
    c.endpoint = "tcp://127.0.0.1:*";
    c.view.width = 32;
    c.view.height = 32;
    c.max_message_bytes = 4096;
    return c;
}

int port_of(const std::string& endpoint) {
    return std::stoi(endpoint.substr(endpoint.rfind(':') + 1));
}

// Writes `bytes` to the port over a plain TCP connection, then closes it.
void raw_tcp(int port, const std::string& bytes) {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    REQUIRE(fd >= 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(static_cast<uint16_t>(port));
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    REQUIRE(::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0);
    CHECK(::send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL) >= 0);
    ::close(fd);
}

// A folder for key files, removed at the end of the test.
struct TempDir {
    fs::path path;
    explicit TempDir(const std::string& name)
        : path(fs::temp_directory_path() / (name + "." + std::to_string(::getpid()))) {
        fs::create_directories(path);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(path, ec);
    }
    std::string file(const std::string& name) const { return (path / name).string(); }
};

void write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

} // namespace

TEST_CASE("security: broken and hostile input gets an error or is dropped; the server lives",
          "[server]") {
    const ServerConfig config = loopback_config();
    FakeTarget target(config.view);
    FrameServer server(config, &target);
    zmq::context_t ctx;

    // Random bytes straight onto the TCP port (seeded): not even a ZMTP greeting.
    std::mt19937 rng(42);
    for (int i = 0; i < 20; ++i) {
        std::string junk(1 + rng() % 2000, '\0');
        for (char& ch : junk) ch = static_cast<char>(rng());
        raw_tcp(port_of(server.endpoint()), junk);
    }

    TestClient c(ctx, server.endpoint());
    const auto err = [&](const std::string& bytes) {
        c.send_raw(bytes);
        const auto m = c.receive_type("reply");
        return m ? m->header.value("error", -1) : -2;
    };
    const int bad = static_cast<int>(ErrorCode::BadRequest);
    CHECK(err("") == bad);
    CHECK(err("not json {") == bad);
    CHECK(err("[1,2,3]") == bad);
    CHECK(err(R"({"type": 5})") == bad);
    CHECK(err(R"({"seq": 1})") == bad);
    CHECK(err(R"({"type": "hello", "protocol": 1, "seq": "one"})") == bad);
    CHECK(err(R"({"type": "hello", "protocol": 99})") ==
          static_cast<int>(ErrorCode::VersionMismatch));
    CHECK(err(R"({"type": "hello", "protocol": "1"})") ==
          static_cast<int>(ErrorCode::VersionMismatch));
    CHECK(err(R"({"type": "list"})") == static_cast<int>(ErrorCode::HelloFirst));
    REQUIRE(code(c.hello()) == 0);
    CHECK(err(R"({"type": "launch_missiles"})") == static_cast<int>(ErrorCode::UnknownRequest));
    CHECK(err(R"({"type": "ping"} trailing)") == bad);
    REQUIRE(code(c.request({{"type", "acquire"}})) == 0);
    CHECK(err(R"({"type": "set"})") == bad);
    CHECK(err(R"({"type": "set", "params": 3})") == bad);
    CHECK(err(R"({"type": "set", "params": {"width": {"x": 1}}})") == bad);
    CHECK(err(R"({"type": "set", "params": {"width": 1e300}})") ==
          static_cast<int>(ErrorCode::InvalidValue));
    CHECK(err(R"({"type": "solver", "command": ["stop"]})") == bad);
    c.send_parts({R"({"type":"ping"})", "second part"});
    const auto multi = c.receive_type("reply");
    REQUIRE(multi);
    CHECK(multi->header["error"] == bad);

    // An oversized message makes ZeroMQ drop that connection: no reply, no crash.
    TestClient big(ctx, server.endpoint());
    REQUIRE(code(big.hello()) == 0);
    big.send_raw(std::string(8192, 'x'));
    CHECK(!big.receive(500));

    // After all that the server still serves.
    CHECK(code(c.request({{"type", "ping"}})) == 0);
    server.publish(target.render(1));
    CHECK(c.receive_type("frame"));
    CHECK(server.stats().errors >= 16);
}

TEST_CASE("security: construction errors are ServerError with a clear message", "[server]") {
    FakeTarget target;
    FrameServer first(loopback_config(), &target);
    ServerConfig same = loopback_config();
    same.endpoint = first.endpoint();
    CHECK_THROWS_WITH(FrameServer(same, &target),
                      Catch::Contains("cannot bind") && Catch::Contains("in use"));

    ServerConfig remote = loopback_config();
    remote.endpoint = "tcp://0.0.0.0:*";
    CHECK_THROWS_WITH(FrameServer(remote, &target), Catch::Contains("not a loopback address"));
    remote.endpoint = "udp://127.0.0.1:5000";
    CHECK_THROWS_WITH(FrameServer(remote, &target), Catch::Contains("only tcp://"));
    for (const char* port : {"70000", "0", "12x", "-1", "123456"}) {
        remote.endpoint = std::string("tcp://127.0.0.1:") + port;
        CHECK_THROWS_WITH(FrameServer(remote, &target), Catch::Contains("1..65535"));
    }

    TempDir dir("fluidray-keys-bad");
    ServerConfig keys = loopback_config();
    keys.curve_secret_key_file = dir.file("missing.key");
    keys.curve_allow_list_file = dir.file("allow.txt");
    CHECK_THROWS_WITH(FrameServer(keys, &target), Catch::Contains("cannot read key file"));
    write(dir.file("bad.key"), "not a key\n");
    keys.curve_secret_key_file = dir.file("bad.key");
    CHECK_THROWS_WITH(FrameServer(keys, &target), Catch::Contains("line 1"));
    write_keypair(dir.file("server.key"), generate_keypair());
    keys.curve_secret_key_file = dir.file("server.key");
    write(dir.file("allow.txt"), "# nobody\n");
    CHECK_THROWS_WITH(FrameServer(keys, &target), Catch::Contains("names no client key"));
    write(dir.file("allow.txt"), generate_keypair().public_z85 + " admin\n");
    CHECK_THROWS_WITH(FrameServer(keys, &target), Catch::Contains("role must be"));
    keys.curve_allow_list_file.clear();
    CHECK_THROWS_WITH(FrameServer(keys, &target), Catch::Contains("needs both"));
}

TEST_CASE("security: CURVE admits listed keys with their roles and rejects the rest",
          "[server]") {
    TempDir dir("fluidray-keys");
    const KeyPair server_keys = generate_keypair();
    const KeyPair steerer = generate_keypair(), watcher = generate_keypair(),
                  stranger = generate_keypair();
    write_keypair(dir.file("server.key"), server_keys);
    write(dir.file("allow.txt"), "# clients\n" + steerer.public_z85 + " steer\n" +
                                     watcher.public_z85 + " watch\n");
    ServerConfig config = loopback_config();
    FakeTarget target(config.view);
    config.curve_secret_key_file = dir.file("server.key");
    config.curve_allow_list_file = dir.file("allow.txt");
    FrameServer server(config, &target);
    CHECK(server.public_key() == server_keys.public_z85);
    CHECK(read_key_file(dir.file("server.key.pub")) == server_keys.public_z85);

    zmq::context_t ctx;
    const CurveKeys steer_keys{server_keys.public_z85, steerer.public_z85, steerer.secret_z85};
    const CurveKeys watch_keys{server_keys.public_z85, watcher.public_z85, watcher.secret_z85};
    const CurveKeys stranger_keys{server_keys.public_z85, stranger.public_z85,
                                  stranger.secret_z85};
    const CurveKeys wrong_server{stranger.public_z85, steerer.public_z85, steerer.secret_z85};

    TestClient s(ctx, server.endpoint(), &steer_keys);
    const auto welcome = s.hello();
    REQUIRE(code(welcome) == 0);
    CHECK((*welcome)["may_steer"] == true);
    CHECK(code(s.request({{"type", "acquire"}})) == 0);

    TestClient w(ctx, server.endpoint(), &watch_keys);
    const auto w_welcome = w.hello();
    REQUIRE(code(w_welcome) == 0);
    CHECK((*w_welcome)["may_steer"] == false);
    CHECK(code(w.request({{"type", "acquire"}})) == static_cast<int>(ErrorCode::Forbidden));
    // Nor may it steer without the lease: set, solver and the view requests are forbidden.
    for (const json& r : {json{{"type", "set"}, {"params", {{"width", 40}}}},
                          json{{"type", "solver"}, {"command", "stop"}},
                          json{{"type", "pause_view"}}, json{{"type", "snapshot"}}})
        CHECK(code(w.request(r)) == static_cast<int>(ErrorCode::Forbidden));
    CHECK(server.view().width == config.view.width);
    CHECK(!server.next_solver_command());

    // A key not in the list, the wrong server key, and no CURVE at all: no handshake, so no
    // reply ever comes (500 ms is plenty on loopback; the allowed clients answer in ~1 ms).
    TestClient x(ctx, server.endpoint(), &stranger_keys);
    CHECK(!x.hello().has_value() == true);
    TestClient y(ctx, server.endpoint(), &wrong_server);
    CHECK(!y.request({{"type", "hello"}, {"protocol", 1}}, 500));
    TestClient z(ctx, server.endpoint());
    CHECK(!z.request({{"type", "hello"}, {"protocol", 1}}, 500));
    CHECK(server.stats().clients == 2);

    server.publish(target.render(1));
    CHECK(w.receive_type("frame"));
}

TEST_CASE("security: 2000 mutated requests from a steering client; the server lives", "[server]") {
    ServerConfig config = loopback_config();
    FakeTarget target(config.view);
    FrameServer server(config, &target);
    zmq::context_t ctx;
    TestClient c(ctx, server.endpoint());
    REQUIRE(code(c.hello()) == 0);
    REQUIRE(code(c.request({{"type", "acquire"}})) == 0);
    const std::vector<std::string> seeds = {
        R"({"type":"set","seq":1,"params":{"camera.eye":[1,2,3],"width":"320","range":"0,1"}})",
        R"({"type":"set","seq":2,"params":{"orbit":[10,5],"zoom":2,"mode":"ao"}})",
        R"({"type":"solver","seq":3,"command":"set","name":"inflow","value":1})",
        R"({"type":"snapshot","seq":4})",
        R"({"type":"list","seq":5})",
    };
    std::mt19937 rng(2024);
    for (int i = 0; i < 2000; ++i) {
        std::string m = seeds[rng() % seeds.size()];
        const int edits = 1 + static_cast<int>(rng() % 4);
        for (int e = 0; e < edits; ++e) {
            const std::size_t at = rng() % m.size();
            switch (rng() % 3) {
            case 0:
                m[at] = static_cast<char>(rng());
                break;
            case 1:
                m.erase(at, 1 + rng() % 4);
                break;
            default:
                m.insert(at, 1, "{}[],:\"0e-"[rng() % 10]);
            }
            if (m.empty()) m = "x";
        }
        c.send_raw(m);
    }
    // Every mutated message was answered or dropped; the server still serves this client.
    // Drain what came back (replies beyond the per-client queue of 64 were dropped).
    int answers = 0;
    while (answers < 5000 && c.receive(500)) ++answers;
    CHECK(answers > 0);
    server.publish(target.render(1));
    CHECK(code(c.request({{"type", "ping"}})) == 0);
    CHECK(server.stats().requests >= 2000);
}

TEST_CASE("security: the limits — clients, message size, unread replies, and hello says them",
          "[server]") {
    ServerConfig config = loopback_config(); // max_message_bytes 4096
    config.max_clients = 3;
    config.client_timeout_s = 600; // nobody is forgotten while the test waits (ASan is slow)
    FakeTarget target(config.view);
    FrameServer server(config, &target);
    zmq::context_t ctx;

    // The hello reply tells a client how often to ping, when it is forgotten and the limit.
    TestClient a(ctx, server.endpoint()), b(ctx, server.endpoint()), c(ctx, server.endpoint());
    const auto welcome = a.hello();
    REQUIRE(code(welcome) == 0);
    CHECK((*welcome)["heartbeat_s"] == config.heartbeat_s);
    CHECK((*welcome)["timeout_s"] == config.client_timeout_s);
    CHECK((*welcome)["max_message_bytes"] == 4096);
    REQUIRE(code(b.hello()) == 0);
    REQUIRE(code(c.hello()) == 0);

    // The client after the last allowed is refused with error 11, and admitted once one left.
    TestClient d(ctx, server.endpoint());
    const auto full = d.hello();
    CHECK(code(full) == static_cast<int>(ErrorCode::TooManyClients));
    CHECK((*full)["code"] == "too_many_clients");
    REQUIRE(code(c.request({{"type", "bye"}})) == 0);
    CHECK(code(d.hello()) == 0);

    // A message of exactly the limit is served; one byte more drops that connection only
    // (ZeroMQ reconnects the socket as a new peer, which the server does not know: error 6).
    auto ping_of_size = [](std::size_t bytes) {
        json j = {{"type", "ping"}, {"seq", 77}, {"pad", ""}};
        j["pad"] = std::string(bytes - j.dump().size(), 'x');
        REQUIRE(j.dump().size() == bytes);
        return j.dump();
    };
    b.send_raw(ping_of_size(4096));
    const auto exact = b.receive_type("reply");
    REQUIRE(exact);
    CHECK(exact->header["error"] == 0);
    CHECK(exact->header["seq"] == 77);
    b.send_raw(ping_of_size(4097));
    // A ping sent before the socket noticed the drop is lost with the old connection: ping
    // until one is answered (bounded: 100 x 200 ms).
    std::optional<Message> after;
    for (int i = 0; i < 100 && !after; ++i) {
        b.send({{"type", "ping"}});
        after = b.receive_type("reply", 200);
    }
    REQUIRE(after);
    CHECK(after->header["error"] == static_cast<int>(ErrorCode::HelloFirst));
    CHECK(code(a.request({{"type", "ping"}})) == 0); // the others go on

    // Unread replies: a client that never reads has at most the outgoing limit queued; the
    // rest of its replies are dropped and counted, never queued without bound. What the kernel
    // buffers between the sockets depends on the machine (an idle one took all of 5 000 pings'
    // replies, 0.35 MB), so the requests are `list`s whose replies add up to the largest TCP send
    // buffer plus 2 MB, more than the sockets can hold (the client's receive buffer is 1 kB and
    // its queue 1 message): whatever the speed, replies are dropped.
    REQUIRE(code(a.request({{"type", "bye"}})) == 0);
    const auto listed = d.request({{"type", "list"}});
    REQUIRE(code(listed) == 0);
    const std::size_t reply_bytes = listed->dump().size();
    std::size_t wmem_max = 4u << 20;
    {
        std::ifstream wmem("/proc/sys/net/ipv4/tcp_wmem");
        std::size_t lo = 0, mid = 0, hi = 0;
        if (wmem >> lo >> mid >> hi) wmem_max = std::max(wmem_max, hi);
    }
    const int requests = static_cast<int>(
        std::min<std::size_t>(50000, (wmem_max + (2u << 20)) / reply_bytes + 1));
    INFO("list reply " << reply_bytes << " bytes, tcp_wmem max " << wmem_max << ", " << requests
                       << " requests");
    REQUIRE(static_cast<std::size_t>(requests) * reply_bytes > wmem_max); // not capped short
    zmq::socket_t lazy(ctx, zmq::socket_type::dealer);
    lazy.set(zmq::sockopt::linger, 0);
    lazy.set(zmq::sockopt::rcvhwm, 1);
    lazy.set(zmq::sockopt::rcvbuf, 1024); // small kernel buffers: the server's queue fills
    lazy.connect(server.endpoint());
    const uint64_t before = server.stats().requests; // every request is counted by now
    lazy.send(zmq::buffer(json({{"type", "hello"}, {"protocol", 1}}).dump()));
    for (int i = 0; i < requests; ++i) lazy.send(zmq::buffer(std::string(R"({"type":"list"})")));
    bool all_handled = false;
    for (int i = 0; i < 12000 && !all_handled; ++i) { // bounded: 120 s
        all_handled = server.stats().requests >= before + requests + 1;
        if (!all_handled) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    REQUIRE(all_handled);
    const uint64_t dropped = server.stats().replies_dropped;
    CHECK(dropped > 0);
    uint64_t received = 0;
    zmq::pollitem_t item{lazy.handle(), 0, ZMQ_POLLIN, 0};
    for (int i = 0; i < requests + 1 && zmq::poll(&item, 1, std::chrono::milliseconds(500)) > 0;
         ++i) {
        zmq::message_t m;
        if (!lazy.recv(m)) break;
        ++received;
    }
    // No reply is both received and counted as dropped, and most are dropped. (Whether every
    // queued one arrives within the poll's 500 ms is the sockets' speed: under ASan 1 to 1 200
    // of 4 326 were still on their way, so equality is not asserted.)
    CHECK(received + dropped <= uint64_t(requests) + 1);
    CHECK(received < uint64_t(requests));
    CHECK(code(d.request({{"type", "ping"}})) == 0); // the server never waited for it
}

TEST_CASE("security: ready before hello is refused, release frees the lease, only its holder's",
          "[server]") {
    const ServerConfig config = loopback_config();
    FakeTarget target(config.view);
    FrameServer server(config, &target);
    zmq::context_t ctx;
    TestClient a(ctx, server.endpoint()), b(ctx, server.endpoint());
    a.send({{"type", "ready"}}); // no reply to ready, except this one: the server does not know a
    const auto refused = a.receive_type("reply");
    REQUIRE(refused);
    CHECK(refused->header["error"] == static_cast<int>(ErrorCode::HelloFirst));
    CHECK(refused->header["request"] == "ready");
    server.publish(target.render(1));
    CHECK(!a.receive_type("frame", 300)); // and it got no credit
    REQUIRE(code(a.hello()) == 0);
    REQUIRE(code(b.hello()) == 0);
    REQUIRE(code(a.request({{"type", "acquire"}})) == 0);
    CHECK(code(b.request({{"type", "release"}})) == 0); // not the holder: nothing changes
    CHECK(server.stats().lease_held);
    CHECK(code(b.request({{"type", "acquire"}})) == static_cast<int>(ErrorCode::LeaseTaken));
    CHECK(code(a.request({{"type", "release"}})) == 0);
    CHECK(!server.stats().lease_held);
    CHECK(code(a.request({{"type", "set"}, {"params", {{"width", 40}}}})) ==
          static_cast<int>(ErrorCode::NotSteerer));
    CHECK(code(b.request({{"type", "acquire"}})) == 0);
    CHECK(code(b.request({{"type", "set"}, {"params", {{"width", 40}}}})) == 0);
}
