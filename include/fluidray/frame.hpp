// fluidray/frame.hpp — ParticleFrame: zero-copy, strided views of a solver's particle arrays.
#pragma once
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace fluidray {

// Element type of an ArrayView; values match the C ABI's fluidray_type.
enum class ScalarType : int32_t { Float32 = 0, Float64 = 1, Int32 = 2, Int64 = 3 };

// Particle kinds, the paper's four classes; values match files and the C ABI.
enum class Kind : int32_t { Inner = 0, Isolated = 1, Wall = 2, FreeSurface = 3 };

// The smoothing lengths a frame may hold, length units: the float surface model stores kernels
// (det G ~ h^-3), which stay normal floats within this range.
constexpr double kMinSmoothingLength = 1e-12, kMaxSmoothingLength = 1e12;

// Size in bytes of one scalar of the given type.
inline std::size_t scalar_size(ScalarType t) {
    return (t == ScalarType::Float64 || t == ScalarType::Int64) ? 8 : 4;
}

// A strided view of `components` scalars per element, owned by someone else (the solver,
// a reader's buffer). stride is in bytes between consecutive elements; 0 means packed.
struct ArrayView {
    const void* data = nullptr;
    ScalarType type = ScalarType::Float32;
    std::ptrdiff_t stride = 0;
    int components = 1;

    bool empty() const { return data == nullptr; }
    std::ptrdiff_t element_stride() const {
        return stride != 0 ? stride : static_cast<std::ptrdiff_t>(scalar_size(type)) * components;
    }
    // Component c of element i, converted to double.
    double get(std::size_t i, int c = 0) const {
        const char* p =
            static_cast<const char*>(data) + static_cast<std::ptrdiff_t>(i) * element_stride() +
            static_cast<std::ptrdiff_t>(c) * static_cast<std::ptrdiff_t>(scalar_size(type));
        switch (type) {
        case ScalarType::Float32:
            return *reinterpret_cast<const float*>(p);
        case ScalarType::Float64:
            return *reinterpret_cast<const double*>(p);
        case ScalarType::Int32:
            return *reinterpret_cast<const int32_t*>(p);
        case ScalarType::Int64:
            return static_cast<double>(*reinterpret_cast<const int64_t*>(p));
        }
        return 0.0;
    }
    // Integer read (for kinds and neighbour lists).
    int64_t get_int(std::size_t i, int c = 0) const {
        const char* p =
            static_cast<const char*>(data) + static_cast<std::ptrdiff_t>(i) * element_stride() +
            static_cast<std::ptrdiff_t>(c) * static_cast<std::ptrdiff_t>(scalar_size(type));
        switch (type) {
        case ScalarType::Int32:
            return *reinterpret_cast<const int32_t*>(p);
        case ScalarType::Int64:
            return *reinterpret_cast<const int64_t*>(p);
        case ScalarType::Float32:
            return static_cast<int64_t>(*reinterpret_cast<const float*>(p));
        case ScalarType::Float64:
            return static_cast<int64_t>(*reinterpret_cast<const double*>(p));
        }
        return 0;
    }
    Eigen::Vector3d vec3(std::size_t i) const { return {get(i, 0), get(i, 1), get(i, 2)}; }

    // Views of plain contiguous arrays.
    static ArrayView of(const float* p, int components = 1) {
        return {p, ScalarType::Float32, 0, components};
    }
    static ArrayView of(const double* p, int components = 1) {
        return {p, ScalarType::Float64, 0, components};
    }
    static ArrayView of(const int32_t* p, int components = 1) {
        return {p, ScalarType::Int32, 0, components};
    }
    static ArrayView of(const int64_t* p, int components = 1) {
        return {p, ScalarType::Int64, 0, components};
    }
};

// A named per-particle scalar for colour mapping (1 component; a vector attribute is
// mapped by magnitude).
struct NamedArray {
    std::string name;
    ArrayView view;
};

// One frame of particles as the solver holds them. Owned particles come first, then
// ghost_count ghosts (copies of neighbours owned by other ranks) in every array.
struct ParticleFrame {
    std::size_t count = 0;       // owned particles
    std::size_t ghost_count = 0; // ghosts, stored after the owned ones
    ArrayView position;          // 3 components, required
    ArrayView velocity;          // 3 components, optional (isolated particles are spheres)
    ArrayView smoothing_length;  // 1 component; optional when constant_h > 0
    double constant_h = 0.0;     // used when smoothing_length is empty, in length units
    ArrayView kind;              // 1 component, codes of Kind; optional (then classified)
    std::vector<NamedArray> attributes;
    // Optional neighbour lists in CSR form: rows for the owned particles (count + 1 offsets,
    // or count + ghost_count + 1), indices into owned + ghosts. Each row must hold every
    // particle within r_s = 1.25 h_i of particle i, each index at most once; more is fine
    // (filtered by distance). validate() checks this (see ValidateOptions).
    ArrayView neighbour_offsets; // Int32 or Int64
    ArrayView neighbour_indices; // Int32 or Int64
    // How the lists were built (docs/ABI.md, "Ghosts and neighbour lists").
    bool neighbour_half = false;     // each pair in one of its two rows only: expanded once
    bool neighbour_self = false;     // every row lists its own particle too: dropped
    double neighbour_radius_h = 0.0; // rows hold every particle within this many h_i; 0 unknown

    // The solver's ghosts. Arrays of ghost_count elements (element 0 = the first ghost, frame
    // index count). With owners given, several ranks use these ghosts instead of building a
    // halo of their own (only a missing shell is exchanged when ghost_width is too thin).
    ArrayView ghost_owner;       // 1 x Int32: the rank that owns the ghost's particle
    ArrayView ghost_owner_index; // 1 x Int32/Int64: its index among that rank's owned ones
    ArrayView ghost_periodic;    // 1 x Int32, optional: 1 = a periodic image (a shifted copy)
    double ghost_width = 0.0;    // every particle within this distance (length units) of an
                                 // owned one is among the ghosts; 0 = unknown
    // Ghosts by global id (docs/ABI.md, "Ghosts by global id"): 1 x Int64 over owned + ghosts,
    // distinct over all ranks' owned particles, a ghost carrying its particle's id. Instead of
    // ghost_owner/_index: several ranks resolve the owners from it (lib/parallel/ghost_ids).
    ArrayView particle_id;

    std::size_t total() const { return count + ghost_count; }
    double h(std::size_t i) const {
        return smoothing_length.empty() ? constant_h : smoothing_length.get(i);
    }
    // The attribute with this name (case-insensitive), or nullptr.
    const NamedArray* find_attribute(const std::string& name) const;
};

// What validate() checks beyond the rules of each array.
struct ValidateOptions {
    // Refuse a ghost at the exact position of an owned particle or of another ghost: ghosts
    // are other ranks' particles, and a second copy would be counted twice in every
    // neighbourhood (a silently different surface). Off for the halo frames lib/parallel
    // builds, where particles of different ranks may legitimately coincide.
    bool distinct_ghosts = true;
    // Radius every neighbour row must cover, in units of the row particle's own h (r_s); a
    // frame whose neighbour_radius_h says its lists were built for less is refused at once.
    double neighbour_radius = 1.25;
    // This process's rank and the communicator's size: a ghost's owner must be in
    // 0..ranks-1, and a ghost owned by this rank must be a periodic image. The in-situ engine
    // sets them; the defaults are one process.
    int rank = 0;
    int ranks = 1;
    // Rows checked for completeness (every particle within neighbour_radius listed) and, for a
    // few of their neighbours, symmetry: a seeded sample of this many rows, or all rows of a
    // smaller frame. Repeated indices and the index range are checked in every row.
    std::size_t neighbour_sample_rows = 256;
    // The attribute that will be colour mapped ("" = none): it must be among the frame's
    // attributes (when the frame has particles), finite, and within float range (the model
    // stores it as float; larger magnitudes would become infinite).
    std::string color_by;
    // How messages name the arrays: "" = "array 'position'"; a prefix names them "<prefix>position"
    // (the C ABI passes "frame->").
    std::string array_prefix;
};

// Throws fluidray::Error(Stage::Input) naming the array and index of the first problem:
// null data with a non-zero count, wrong component counts, NaN/Inf positions or
// velocities, h <= 0 or not finite, kind codes outside 0..3, neighbour lists out of range,
// with a repeated index in a row, built for too small a radius, or (sampled) missing a
// particle within the radius, ghosts that duplicate a particle, ghost owners outside the
// communicator, ghosts of this rank that are not periodic images (see ValidateOptions), and
// particle ids that repeat among the owned particles, are negative, or (one rank) name no owned
// particle at a ghost.
void validate(const ParticleFrame& frame, const ValidateOptions& options = {});

} // namespace fluidray
