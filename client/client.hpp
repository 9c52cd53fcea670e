// client/client.hpp — the fluidray-client session: connect, steer with --set, receive frames,
// write them and the stats. The command line is SPEC.md's; docs/PROTOCOL.md is the protocol.
#pragma once
#include <string>
#include <vector>

namespace fluidray::client {

struct Options {
    std::string endpoint;
    int frames = 1;         // frames to receive (those reflecting every --set)
    double timeout_s = 10;  // longest wait for an answer or the next frame
    std::string out_dir;    // empty: frames are not written
    std::vector<std::string> sets; // KEY=VALUE, applied in order
    std::string stats_file;
    bool quiet = false;
    std::string server_key_file; // CURVE: the server's public key file
    std::string key_file;        // CURVE: this client's secret key file
};

// Runs one session; returns the exit code (0: all frames arrived; 1: timeout, refusal or error,
// with one line on stderr).
int run(const Options& options);

} // namespace fluidray::client
