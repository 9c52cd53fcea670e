// fluidray/io.hpp — particle files in (VTK legacy, PLY, CSV), images and meshes out/in.
#pragma once
#include "fluidray/frame.hpp"
#include "fluidray/render.hpp"
#include <string>
#include <vector>

namespace fluidray {

// Particles read from a file, owning their arrays; frame() gives the zero-copy views.
struct ParticleData {
    std::vector<double> position;        // 3 per particle
    std::vector<double> velocity;        // 3 per particle, or empty
    std::vector<double> smoothing_length;// 1 per particle, or empty
    std::vector<int32_t> kind;           // or empty
    std::vector<std::string> attribute_names;
    std::vector<std::vector<double>> attributes; // scalar per particle (vectors: magnitude)
    std::size_t count() const { return position.size() / 3; }
    // Views of the arrays above; constant_h is used when there is no smoothing length.
    ParticleFrame frame(double constant_h = 0.0) const;
};

// Reads .vtk (legacy ASCII/binary), .ply or .csv by extension. Throws Error(Stage::IO)
// with one clear line on a missing file, unknown format or malformed content.
ParticleData read_particles(const std::string& path);

// Writes the RGBA8 image as PNG (or any format OpenImageIO knows by extension).
void write_image(const std::string& path, const Image& image);
// Writes the depth channel as a single-channel float image (EXR).
void write_depth(const std::string& path, const Image& image);
// Reads a single-channel float depth image written by write_depth.
Image read_depth(const std::string& path);
// Reads an RGBA8 image (PNG) — for golden-image tests.
Image read_image(const std::string& path);

// Loads triangles from a Wavefront OBJ file (v and f lines; polygons fan-triangulated).
TriangleMesh read_obj(const std::string& path);

} // namespace fluidray
