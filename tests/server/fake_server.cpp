// tests/server/fake_server.cpp — a frame server in front of the fake renderer, for the client
// tests: prints its endpoint on the first line of stdout, publishes while watched, and exits
// after --seconds. Usage: fake_server [--endpoint E] [--seconds S] [--fps F] [--reduced 1]
//                                     [--curve-key FILE --allow-list FILE]
// --reduced 1: every other frame is a reduced one (half size, "reduced": true), as the engine
// sends first after a steering change.
#include "fake_target.hpp"
#include "server/frame_server.hpp"
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>

using namespace fluidray::server;

int main(int argc, char** argv) {
    ServerConfig config;
    config.endpoint = "tcp://127.0.0.1:*";
    config.view.width = 160;
    config.view.height = 90;
    double seconds = 30, fps = 50;
    bool reduced = false;
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string key = argv[i], value = argv[i + 1];
        if (key == "--endpoint") config.endpoint = value;
        else if (key == "--seconds") seconds = std::stod(value);
        else if (key == "--fps") fps = std::stod(value);
        else if (key == "--reduced") reduced = value == "1";
        else if (key == "--curve-key") config.curve_secret_key_file = value;
        else if (key == "--allow-list") config.curve_allow_list_file = value;
        else {
            std::fprintf(stderr, "fake_server: unknown option %s\n", key.c_str());
            return 2;
        }
    }
    try {
        test::FakeTarget target(config.view);
        FrameServer server(config, &target);
        std::printf("%s\n", server.endpoint().c_str());
        std::fflush(stdout);
        const auto period = std::chrono::duration<double>(1.0 / fps);
        const long steps = static_cast<long>(seconds * fps);
        for (long step = 1; step <= steps; ++step) {
            if (server.watched() && !target.paused()) {
                Frame f = target.render(step);
                if (reduced && step % 2 == 1) {
                    f.reduced = true;
                    f.width /= 2;
                    f.height /= 2;
                    f.rgba.resize(4ull * f.width * f.height);
                    f.depth.clear();
                }
                server.publish(std::move(f));
            }
            std::this_thread::sleep_for(period);
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "fake_server: %s\n", e.what());
        return 1;
    }
    return 0;
}
