// checksum.cpp — memory and state checksums of the mock solver.
#include "checksum.hpp"

#include <cstring>

namespace fluidray::mock {
namespace {

uint64_t fnv1a(const void* data, std::size_t bytes, uint64_t h) {
    const unsigned char* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < bytes; ++i) {
        h ^= p[i];
        h *= 0x100000001b3ull;
    }
    return h;
}

uint64_t mix(uint64_t x) {
    x ^= x >> 33;
    x *= 0xff51afd7ed558ccdull;
    x ^= x >> 33;
    x *= 0xc4ceb9fe1a85ec53ull;
    return x ^ (x >> 33);
}

} // namespace

uint64_t memory_checksum(const std::vector<Particle>& parts,
                         std::initializer_list<const std::vector<int32_t>*> arrays) {
    uint64_t h = 0xcbf29ce484222325ull;
    h = fnv1a(parts.data(), parts.size() * sizeof(Particle), h);
    for (const std::vector<int32_t>* a : arrays)
        h = fnv1a(a->data(), a->size() * sizeof(int32_t), h);
    return h;
}

uint64_t state_checksum(const std::vector<Particle>& parts, std::size_t owned, MPI_Comm comm) {
    uint64_t sum = 0;
    for (std::size_t i = 0; i < owned; ++i) {
        const Particle& p = parts[i];
        uint64_t h = mix(static_cast<uint64_t>(p.id) + 1);
        const double values[8] = {p.x[0], p.x[1], p.x[2], p.v[0],
                                  p.v[1], p.v[2], p.rho,  static_cast<double>(p.kind)};
        for (double v : values) {
            uint64_t bits;
            std::memcpy(&bits, &v, sizeof bits);
            h = mix(h ^ bits);
        }
        sum += h; // commutative: independent of which rank holds the particle, and in which order
    }
    MPI_Allreduce(MPI_IN_PLACE, &sum, 1, MPI_UINT64_T, MPI_SUM, comm);
    return sum;
}

} // namespace fluidray::mock
