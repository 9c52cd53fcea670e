// server/curve.hpp — CURVE key files and the allow-list that maps client keys to roles.
#pragma once
#include <map>
#include <string>

namespace fluidray::server {

enum class Role : int { Watch = 0, Steer = 1 };
const char* role_name(Role r) noexcept;

struct KeyPair {
    std::string public_z85, secret_z85; // 40 characters each
};

KeyPair generate_keypair();
// Writes PATH (the secret key) with mode 0600 and PATH.pub (the public key), one Z85 line each.
void write_keypair(const std::string& path, const KeyPair& keys);
// Reads a key file: one 40-character Z85 key; blank lines and lines starting with '#' are
// skipped. Throws ServerError naming the file on anything else.
std::string read_key_file(const std::string& path);
// The public key of a secret key (both Z85). Throws ServerError when it is not a key.
std::string public_key_of(const std::string& secret_z85);
// Reads an allow-list: lines "<public key, Z85> <watch|steer>", '#' comments. Keys in the map
// are the 32 raw bytes, as the ZAP handler receives them. Throws ServerError with the line.
std::map<std::string, Role> read_allow_list(const std::string& path);

} // namespace fluidray::server
