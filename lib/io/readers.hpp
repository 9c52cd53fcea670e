// The particle file readers and what they share: the raw named arrays a reader produces and
// the step that assigns them to roles (position, velocity, h, kind, attributes) by name.
#pragma once
#include "fluidray/io.hpp"
#include "io/source.hpp"
#include <string>
#include <vector>

namespace fluidray::detail {

// One named per-point array as found in the file.
struct RawArray {
    std::string name;
    int components = 1;
    std::vector<double> values; // components per point
};

// What a reader hands over: the points and every point array.
struct RawParticles {
    std::vector<double> position; // 3 per point
    std::vector<RawArray> arrays;
};

// The readers, on a file already in memory (read_particles() opens it; the fuzz targets in
// tests/fuzz/ hand bytes over directly). Errors name s.path().
RawParticles read_vtk(Source s);
RawParticles read_ply(Source s);
RawParticles read_csv(Source s);
TriangleMesh read_obj(Source s);

// Columns of a table (PLY properties, CSV header) grouped into arrays: x/y/z-like triples
// with a common prefix become one 3-component array named by the prefix ("" for plain x,y,z).
struct ColumnGroup {
    std::string name;         // as in the file (prefix without its separator)
    std::vector<int> columns; // 1 or 3 column indices
};
std::vector<ColumnGroup> group_columns(const std::vector<std::string>& names);

// Table (column-wise values, all of `rows` rows) -> RawParticles. Throws naming `path` when
// no position columns exist.
RawParticles table_to_raw(const std::string& path, const std::vector<std::string>& names,
                          const std::vector<std::vector<double>>& columns);

// Assigns roles by name (case-insensitive) and checks the array lengths.
ParticleData assemble(const std::string& path, RawParticles&& raw);

} // namespace fluidray::detail
