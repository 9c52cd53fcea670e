// tests/server/test_security.cpp — hostile and broken input (random bytes on the port,
// oversized and multi-part messages, wrong JSON types, unknown requests) leaves the server
// serving; CURVE with an allow-list; construction errors are ServerError.
#include "client_helper.hpp"
#include "fake_target.hpp"
#include "server/curve.hpp"
#include "server/frame_server.hpp"
#include <arpa/inet.h>
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <netinet/in.h>
#include <random>
#include <sys/socket.h>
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
