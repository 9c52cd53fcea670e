// Binary legacy VTK writer: POINTS and POINT_DATA as big-endian doubles (ints for kind).
#include "vtk_writer.hpp"
#include "fluidray/error.hpp"
#include <cstdio>
#include <cstring>
#include <fstream>
#include <vector>

namespace fluidray {
namespace {

template <class T> void put_be(std::vector<char>& out, T value) {
    char b[sizeof(T)];
    std::memcpy(b, &value, sizeof(T));
    for (std::size_t i = 0; i < sizeof(T); ++i)
        out.push_back(b[sizeof(T) - 1 - i]);
}

void put_doubles(std::vector<char>& out, const std::vector<double>& v) {
    out.reserve(out.size() + v.size() * 8);
    for (double x : v)
        put_be(out, x);
}

void put_text(std::vector<char>& out, const std::string& s) {
    out.insert(out.end(), s.begin(), s.end());
}

} // namespace

void write_vtk_binary(const std::string& path, const ParticleData& d) {
    const std::size_t n = d.count();
    std::vector<char> out;
    put_text(out,
             "# vtk DataFile Version 3.0\nfluidray generated frame\nBINARY\nDATASET POLYDATA\n");
    put_text(out, "POINTS " + std::to_string(n) + " double\n");
    put_doubles(out, d.position);
    put_text(out, "\nPOINT_DATA " + std::to_string(n) + "\n");
    if (!d.velocity.empty()) {
        put_text(out, "VECTORS velocity double\n");
        put_doubles(out, d.velocity);
        put_text(out, "\n");
    }
    if (!d.smoothing_length.empty()) {
        put_text(out, "SCALARS h double 1\nLOOKUP_TABLE default\n");
        put_doubles(out, d.smoothing_length);
        put_text(out, "\n");
    }
    if (!d.kind.empty()) {
        put_text(out, "SCALARS kind int 1\nLOOKUP_TABLE default\n");
        for (int32_t k : d.kind)
            put_be(out, k);
        put_text(out, "\n");
    }
    for (std::size_t a = 0; a < d.attributes.size(); ++a) {
        put_text(out, "SCALARS " + d.attribute_names[a] + " double 1\nLOOKUP_TABLE default\n");
        put_doubles(out, d.attributes[a]);
        put_text(out, "\n");
    }
    const std::string tmp = path + ".tmp";
    {
        std::ofstream f(tmp, std::ios::binary);
        if (!f) throw Error(Stage::IO, "cannot open '" + tmp + "' for writing");
        f.write(out.data(), static_cast<std::streamsize>(out.size()));
        if (!f) throw Error(Stage::IO, "writing '" + tmp + "' failed");
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0)
        throw Error(Stage::IO, "cannot rename '" + tmp + "' to '" + path + "'");
}

} // namespace fluidray
