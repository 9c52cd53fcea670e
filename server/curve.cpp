// server/curve.cpp — key files and allow-lists for CURVE, on libzmq's Z85 and key helpers.
#include "server/curve.hpp"
#include "server/frame_server.hpp"
#include <fstream>
#include <sstream>
#include <sys/stat.h>
#include <zmq.h>

namespace fluidray::server {

namespace {

std::string trim(const std::string& s) {
    const auto b = s.find_first_not_of(" \t\r\n");
    if (b == std::string::npos) return "";
    const auto e = s.find_last_not_of(" \t\r\n");
    return s.substr(b, e - b + 1);
}

bool is_z85_key(const std::string& z85) {
    uint8_t raw[32];
    return z85.size() == 40 && zmq_z85_decode(raw, z85.c_str()) != nullptr;
}

std::string raw_key(const std::string& z85) {
    uint8_t raw[32];
    zmq_z85_decode(raw, z85.c_str());
    return std::string(reinterpret_cast<const char*>(raw), 32);
}

void write_line(const std::string& path, const std::string& line, bool secret) {
    std::ofstream f(path, std::ios::trunc);
    if (!f) throw ServerError("cannot write key file '" + path + "'");
    if (secret) ::chmod(path.c_str(), 0600);
    f << line << "\n";
    if (!f) throw ServerError("cannot write key file '" + path + "'");
}

} // namespace

const char* role_name(Role r) noexcept { return r == Role::Steer ? "steer" : "watch"; }

KeyPair generate_keypair() {
    char pub[41], sec[41];
    if (zmq_curve_keypair(pub, sec) != 0)
        throw ServerError("this libzmq cannot make CURVE keys (built without libsodium?)");
    return {pub, sec};
}

void write_keypair(const std::string& path, const KeyPair& keys) {
    write_line(path, keys.secret_z85, true);
    write_line(path + ".pub", keys.public_z85, false);
}

std::string read_key_file(const std::string& path) {
    std::ifstream f(path);
    if (!f) throw ServerError("cannot read key file '" + path + "'");
    std::string line, key;
    int n = 0;
    while (std::getline(f, line) && n < 1000) {
        ++n;
        line = trim(line);
        if (line.empty() || line[0] == '#') continue;
        if (!key.empty() || !is_z85_key(line))
            throw ServerError("key file '" + path + "' line " + std::to_string(n) +
                              ": expected one 40-character Z85 key");
        key = line;
    }
    if (key.empty()) throw ServerError("key file '" + path + "' holds no key");
    return key;
}

std::string public_key_of(const std::string& secret_z85) {
    if (!is_z85_key(secret_z85)) throw ServerError("not a Z85 CURVE key");
    char pub[41];
    if (zmq_curve_public(pub, secret_z85.c_str()) != 0)
        throw ServerError("this libzmq cannot derive CURVE keys");
    return pub;
}

std::map<std::string, Role> read_allow_list(const std::string& path) {
    std::ifstream f(path);
    if (!f) throw ServerError("cannot read allow-list '" + path + "'");
    std::map<std::string, Role> out;
    std::string line;
    int n = 0;
    while (std::getline(f, line) && n < 100000) {
        ++n;
        line = trim(line);
        if (line.empty() || line[0] == '#') continue;
        std::istringstream ss(line);
        std::string key, role, extra;
        ss >> key >> role >> extra;
        const std::string where = "allow-list '" + path + "' line " + std::to_string(n) + ": ";
        if (!is_z85_key(key)) throw ServerError(where + "expected a 40-character Z85 public key");
        if (role != "watch" && role != "steer")
            throw ServerError(where + "role must be 'watch' or 'steer', not '" + role + "'");
        if (!extra.empty()) throw ServerError(where + "unexpected '" + extra + "'");
        out[raw_key(key)] = role == "steer" ? Role::Steer : Role::Watch;
    }
    if (out.empty()) throw ServerError("allow-list '" + path + "' names no client key");
    return out;
}

} // namespace fluidray::server
