// client/main.cpp — fluidray-client ENDPOINT [--frames N] [--timeout S] [--out DIR]
// [--set KEY=VALUE]... [--stats FILE] [--quiet]; --keygen PATH writes a CURVE key pair.
#include "client/client.hpp"
#include "server/curve.hpp"
#include <CLI/CLI.hpp>
#include <cstdio>

int main(int argc, char** argv) {
    fluidray::client::Options o;
    std::string keygen;
    CLI::App app{"fluidray-client: watch and steer a fluidray frame server"};
    app.add_option("endpoint", o.endpoint, "server endpoint, e.g. tcp://127.0.0.1:5560");
    app.add_option("--frames", o.frames, "frames to receive (default 1)")
        ->check(CLI::Range(1, 1000000));
    app.add_option("--timeout", o.timeout_s, "seconds to wait for an answer or a frame")
        ->check(CLI::PositiveNumber);
    app.add_option("--out", o.out_dir, "write each frame into this folder");
    app.add_option("--set", o.sets, "steer: KEY=VALUE (e.g. mode=ao, camera.eye=1,2,3)")
        ->allow_extra_args(false); // one value per --set, so ENDPOINT may follow it
    app.add_option("--stats", o.stats_file, "write session stats as JSON");
    app.add_flag("--quiet", o.quiet, "no line per frame");
    app.add_option("--server-key", o.server_key_file, "CURVE: the server's public key file");
    app.add_option("--key", o.key_file, "CURVE: this client's secret key file");
    app.add_option("--keygen", keygen, "write a CURVE key pair to PATH and PATH.pub, then exit");
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        if (e.get_exit_code() == 0) return app.exit(e);
        std::fprintf(stderr, "fluidray-client: %s\n", e.what());
        return 1;
    }
    if (!keygen.empty()) {
        try {
            fluidray::server::write_keypair(keygen, fluidray::server::generate_keypair());
            return 0;
        } catch (const std::exception& e) {
            std::fprintf(stderr, "fluidray-client: %s\n", e.what());
            return 1;
        }
    }
    if (o.endpoint.empty()) {
        std::fprintf(stderr, "fluidray-client: an ENDPOINT is required\n");
        return 1;
    }
    return fluidray::client::run(o);
}
