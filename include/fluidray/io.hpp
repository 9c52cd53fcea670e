// fluidray/io.hpp — particle files in (VTK legacy, PLY, CSV), images and meshes out/in.
#pragma once
#include "fluidray/frame.hpp"
#include "fluidray/render.hpp"
#include <string>
#include <vector>

namespace fluidray {

// Particles read from a file, owning their arrays; frame() gives the zero-copy views.
struct ParticleData {
    std::vector<double> position;         // 3 per particle
    std::vector<double> velocity;         // 3 per particle, or empty
    std::vector<double> smoothing_length; // 1 per particle, or empty
    std::vector<int32_t> kind;            // or empty
    std::vector<std::string> attribute_names;
    std::vector<std::vector<double>> attributes; // scalar per particle (vectors: magnitude)
    std::size_t count() const { return position.size() / 3; }
    // Views of the arrays above; constant_h is used when there is no smoothing length.
    ParticleFrame frame(double constant_h = 0.0) const;
};

// Reads .vtk (legacy ASCII/binary), .ply or .csv by extension (case-insensitive). Throws
// Error(Stage::IO) with one line naming the file on a missing file, unknown format, malformed
// header, truncated data or mismatched array lengths. Values are not checked here (NaN, h <= 0):
// validate(frame()) names the array and index. Arrays are found by name, case-insensitive
// (docs/IO.md): positions are the VTK points or the x,y,z columns; velocity is 'velocity',
// 'vel' or 'v' (3 components, or vx,vy,vz columns); h is 'h', 'smoothing_length' or 'hsml';
// 'kind' holds Kind codes. Every array (velocity, h and kind included) is also kept as an
// attribute under its file name, vectors by magnitude.
ParticleData read_particles(const std::string& path);

// Image writers below write to a temporary file in the same folder and rename it, so an
// interrupted or failed write never leaves a partial file under `path`.

// Throws Error(Stage::IO) unless `path` can be written as an image: its folder exists and
// OpenImageIO has a writer for its extension. Lets a program fail before a long render.
void check_image_path(const std::string& path);
// Writes `text` to `path` atomically (temporary file + rename).
void write_text(const std::string& path, const std::string& text);

// Writes the RGBA8 image as PNG (or any format OpenImageIO knows by extension).
void write_image(const std::string& path, const Image& image);
// Writes the depth channel as a single-channel float image (EXR), channel "Z"; +inf stays.
void write_depth(const std::string& path, const Image& image);
// Reads a single-channel float depth image written by write_depth.
Image read_depth(const std::string& path);
// Reads an RGBA8 image (PNG) — for golden-image tests.
Image read_image(const std::string& path);

// Loads triangles from a Wavefront OBJ file: v and f lines (f with v, v/vt, v/vt/vn, v//vn and
// negative indices), polygons fan-triangulated; other lines are ignored.
TriangleMesh read_obj(const std::string& path);

} // namespace fluidray
