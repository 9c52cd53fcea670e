// libFuzzer target for one particle or mesh reader (FLUIDRAY_FUZZ_FORMAT: vtk, ply, csv, obj):
// the input bytes are the file. A reader must return particles whose arrays agree or throw
// fluidray::Error; any other exception, a crash, a sanitizer report or a leak is a bug.
#include "fluidray/error.hpp"
#include "fluidray/frame.hpp"
#include "fluidray/render.hpp"
#include "io/readers.hpp"
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#ifndef FLUIDRAY_FUZZ_FORMAT
#error "define FLUIDRAY_FUZZ_FORMAT as vtk, ply, csv or obj"
#endif
#define FLUIDRAY_STR2(x) #x
#define FLUIDRAY_STR(x) FLUIDRAY_STR2(x)

namespace {

using namespace fluidray;
using namespace fluidray::detail;

constexpr const char* format = FLUIDRAY_STR(FLUIDRAY_FUZZ_FORMAT);

[[noreturn]] void broken(const char* what) {
    std::fprintf(stderr, "fuzz %s: %s\n", format, what);
    std::abort();
}

void read_particle_file(Source s) {
    RawParticles raw;
    if (std::strcmp(format, "vtk") == 0)
        raw = read_vtk(std::move(s));
    else if (std::strcmp(format, "ply") == 0)
        raw = read_ply(std::move(s));
    else
        raw = read_csv(std::move(s));
    const ParticleData d = assemble(std::string("fuzz.") + format, std::move(raw));
    // What assemble() promises: whole triples and one entry per point in every array.
    const std::size_t n = d.position.size() / 3;
    if (d.position.size() != 3 * n) broken("positions are not triples");
    if (!d.velocity.empty() && d.velocity.size() != 3 * n) broken("velocity length");
    if (!d.smoothing_length.empty() && d.smoothing_length.size() != n) broken("h length");
    if (!d.kind.empty() && d.kind.size() != n) broken("kind length");
    if (d.attributes.size() != d.attribute_names.size()) broken("attribute names");
    for (const auto& a : d.attributes)
        if (a.size() != n) broken("attribute length");
    // The views of the result go through the frame checks, as the CLI does.
    try {
        validate(d.frame(0.1));
    } catch (const Error&) {
    }
}

void read_mesh_file(Source s) {
    const TriangleMesh m = read_obj(std::move(s));
    if (m.indices.size() % 3 != 0) broken("indices are not triangles");
    for (const auto& v : m.vertices)
        if (!v.allFinite()) broken("a vertex that is not finite"); // as read_obj promises
    for (uint32_t i : m.indices)
        if (i >= m.vertices.size()) broken("index out of range");
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
    Source s = Source::from_memory(std::string("fuzz.") + format,
                                   std::string(reinterpret_cast<const char*>(data), size));
    try {
        if (std::strcmp(format, "obj") == 0)
            read_mesh_file(std::move(s));
        else
            read_particle_file(std::move(s));
    } catch (const Error&) {
        // A clean error is a correct answer to a bad file.
    }
    return 0;
}
