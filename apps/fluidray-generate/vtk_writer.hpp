// Binary legacy VTK (big-endian POLYDATA) writer for ParticleData, so that generated frames
// go through the same readers as solver output.
#pragma once
#include "fluidray/io.hpp"
#include <string>

namespace fluidray {

// Writes positions, velocity, smoothing length, kind and every attribute; throws Error(IO).
void write_vtk_binary(const std::string& path, const ParticleData& data);

} // namespace fluidray
