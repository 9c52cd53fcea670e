// Validation of a ParticleFrame: every problem is reported with the array and the index.
#include "fluidray/frame.hpp"
#include "fluidray/error.hpp"
#include "core/row_entries.hpp"
#include <algorithm>
#include <array>
#include <cctype>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <unordered_map>
#include <utility>

namespace fluidray {

namespace {

bool iequals(const std::string& a, const std::string& b) {
    return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
               return std::tolower(static_cast<unsigned char>(x)) ==
                      std::tolower(static_cast<unsigned char>(y));
           });
}

[[noreturn]] void fail(const std::string& msg) {
    throw Error(Stage::Input, msg);
}

// How messages name an array: "array 'position'", or "<prefix>position" when the caller knows
// the arrays by other names (ValidateOptions::array_prefix; the C ABI's "frame->position").
// Set by validate() for the duration of the call, read by the checks below.
thread_local const std::string* array_prefix = nullptr;

std::string array_label(const std::string& name) {
    return array_prefix != nullptr ? *array_prefix + name : "array '" + name + "'";
}

void check_view(const ArrayView& v, const char* name, int components, std::size_t n,
                bool required) {
    if (v.data == nullptr) {
        if (required && n > 0) {
            std::ostringstream s;
            s << array_label(name) << " is null but the frame has " << n << " particles";
            fail(s.str());
        }
        return;
    }
    if (v.components != components) {
        std::ostringstream s;
        s << array_label(name) << " has " << v.components << " components, expected " << components;
        fail(s.str());
    }
    const auto t = static_cast<int>(v.type);
    if (t < 0 || t > 3) {
        std::ostringstream s;
        s << array_label(name) << " has unknown scalar type " << t;
        fail(s.str());
    }
    const std::ptrdiff_t min_stride = static_cast<std::ptrdiff_t>(scalar_size(v.type)) * components;
    if (v.stride != 0 && v.stride < min_stride) {
        std::ostringstream s;
        s << array_label(name) << " has stride " << v.stride << " bytes, smaller than one element ("
          << min_stride << " bytes)";
        fail(s.str());
    }
}

// h outside [kMinSmoothingLength, kMaxSmoothingLength] is refused up front instead of failing
// late in a stage.
constexpr const char* h_range_text =
    ", outside 1e-12..1e12 length units (the float surface model's range); rescale the length unit";
bool h_representable(double h) {
    return h >= kMinSmoothingLength && h <= kMaxSmoothingLength;
}

void check_finite(const ArrayView& v, const char* name, std::size_t n) {
    if (v.empty()) return;
    for (std::size_t i = 0; i < n; ++i)
        for (int c = 0; c < v.components; ++c)
            if (!std::isfinite(v.get(i, c))) {
                std::ostringstream s;
                s << array_label(name) << " has a non-finite value at index " << i << " (component "
                  << c << ")";
                fail(s.str());
            }
}

uint64_t splitmix64(uint64_t z) {
    z += 0x9e3779b97f4a7c15ULL;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

// Every entry of the rows (for_each_row_entry), once their index type is known to be one.
template <class Fn> void for_each_entry(const ParticleFrame& f, Fn&& fn) {
    if (f.neighbour_indices.type != ScalarType::Int32 &&
        f.neighbour_indices.type != ScalarType::Int64)
        fail(array_label("neighbour_indices") + " must hold int32 or int64 indices");
    detail::for_each_row_entry(f, fn);
}

// Every row: indices in range and none repeated (one pass over all entries, a stamp per
// particle). A repeated index would count that neighbour twice in every sum over the row.
void check_rows_indices(const ParticleFrame& f) {
    const std::size_t n = f.total();
    std::vector<uint32_t> stamp(n, std::numeric_limits<uint32_t>::max());
    for_each_entry(f, [&](std::size_t i, int64_t k, int64_t j) {
        if (j < 0 || static_cast<std::size_t>(j) >= n) {
            std::ostringstream s;
            s << array_label("neighbour_indices") << " has index " << j << " at entry " << k
              << ", outside 0.." << (n == 0 ? 0 : n - 1);
            fail(s.str());
        }
        uint32_t& seen = stamp[static_cast<std::size_t>(j)];
        if (seen == static_cast<uint32_t>(i)) {
            std::ostringstream s;
            s << array_label("neighbour_indices") << " repeats index " << j
              << " in the row of particle " << i << " (entries " << f.neighbour_offsets.get_int(i)
              << ".." << f.neighbour_offsets.get_int(i + 1) - 1
              << "); a row lists each particle at most once";
            fail(s.str());
        }
        seen = static_cast<uint32_t>(i);
    });
}

// Whether row i of the frame's lists holds j (a linear scan: rows are short).
bool row_lists(const ParticleFrame& f, std::size_t i, std::size_t j) {
    const int64_t b = f.neighbour_offsets.get_int(i), e = f.neighbour_offsets.get_int(i + 1);
    for (int64_t k = b; k < e; ++k)
        if (static_cast<std::size_t>(f.neighbour_indices.get_int(static_cast<std::size_t>(k))) == j)
            return true;
    return false;
}

// One sampled row of the completeness check.
struct SampledRow {
    std::size_t i;
    Eigen::Vector3d x;
    double r;                     // required radius, length units
    std::vector<uint32_t> listed; // the row's indices (half lists: both directions), sorted
};

// Rounding allowance of "within r" between two positions: a solver that computed its lists in
// the precision of its positions may decide a pair at the very edge the other way.
double edge_slack(const ParticleFrame& f, double r, const Eigen::Vector3d& a,
                  const Eigen::Vector3d& b) {
    const double eps = f.position.type == ScalarType::Float32 ? FLT_EPSILON : DBL_EPSILON;
    return 1e-5 * r + 4.0 * eps * std::max(a.cwiseAbs().maxCoeff(), b.cwiseAbs().maxCoeff());
}

[[noreturn]] void fail_missing(const ParticleFrame& f, const ValidateOptions& o, std::size_t i,
                               std::size_t j, double d, std::size_t sampled) {
    std::ostringstream s;
    s << array_label("neighbour_indices") << ": the row of particle " << i;
    if (f.neighbour_half)
        s << " misses particle " << j << " at distance " << d / f.h(i)
          << " h_i, and no other row lists the pair (with neighbour_half each pair within "
          << o.neighbour_radius << " h_i must be in one of its two rows, a pair with a ghost in "
          << "the owned particle's row; checked on " << sampled << " sampled rows)";
    else
        s << " misses particle " << j << " at distance " << d / f.h(i)
          << " h_i (a row must list every particle within " << o.neighbour_radius
          << " h_i; checked on " << sampled << " sampled rows)";
    if (!f.neighbour_half && j < f.count && row_lists(f, j, i))
        s << "; row " << j << " does list " << i
          << " (a half list, each pair once? rows need both directions, or set neighbour_half)";
    fail(s.str());
}

// Half lists: the sampled rows get the entries of the other direction, from one pass over all
// rows. A pair listed in both of its rows would then be counted twice: refused.
void add_other_direction(const ParticleFrame& f, std::vector<SampledRow>& rows) {
    constexpr uint32_t none = std::numeric_limits<uint32_t>::max();
    std::vector<uint32_t> slot(f.count, none);
    for (std::size_t s = 0; s < rows.size(); ++s)
        slot[rows[s].i] = static_cast<uint32_t>(s);
    for_each_entry(f, [&](std::size_t r, int64_t, int64_t j) {
        if (static_cast<std::size_t>(j) < f.count && static_cast<std::size_t>(j) != r &&
            slot[static_cast<std::size_t>(j)] != none)
            rows[slot[static_cast<std::size_t>(j)]].listed.push_back(static_cast<uint32_t>(r));
    });
    for (SampledRow& row : rows) {
        std::sort(row.listed.begin(), row.listed.end());
        const auto twice = std::adjacent_find(row.listed.begin(), row.listed.end());
        if (twice != row.listed.end()) {
            std::ostringstream s;
            s << array_label("neighbour_indices") << ": particles " << row.i << " and " << *twice
              << " list each other, but neighbour_half says each pair is in one of its two "
                 "rows only (a full list? then leave neighbour_half 0)";
            fail(s.str());
        }
    }
}

// Completeness on a seeded sample of rows: every particle within neighbour_radius h_i of a
// sampled particle i must be listed in its row (half lists: in its row or in the other's;
// every particle looked up in a table of the sampled rows' cells), and for
// a full list, for up to 8 listed owned neighbours j of each sampled row, row j must list i
// when i is within j's own radius (a cheap look at rows outside the sample).
void check_rows_complete(const ParticleFrame& f, const ValidateOptions& o) {
    if (f.count == 0 || o.neighbour_sample_rows == 0) return;
    std::vector<std::size_t> picks;
    if (f.count <= o.neighbour_sample_rows) {
        for (std::size_t i = 0; i < f.count; ++i)
            picks.push_back(i);
    } else {
        // A fixed seed: the same frame is always checked on the same rows.
        for (std::size_t k = 0; k < o.neighbour_sample_rows; ++k)
            picks.push_back(static_cast<std::size_t>(splitmix64(0x6e62726f77ULL + k) % f.count));
        std::sort(picks.begin(), picks.end());
        picks.erase(std::unique(picks.begin(), picks.end()), picks.end());
    }
    std::vector<SampledRow> rows;
    rows.reserve(picks.size());
    double r_max = 0.0;
    for (std::size_t i : picks) {
        SampledRow row{i, f.position.vec3(i), o.neighbour_radius * f.h(i), {}};
        const int64_t b = f.neighbour_offsets.get_int(i), e = f.neighbour_offsets.get_int(i + 1);
        for (int64_t k = b; k < e; ++k)
            row.listed.push_back(
                static_cast<uint32_t>(f.neighbour_indices.get_int(static_cast<std::size_t>(k))));
        std::sort(row.listed.begin(), row.listed.end());
        r_max = std::max(r_max, row.r);
        rows.push_back(std::move(row));
    }
    if (f.neighbour_half) add_other_direction(f, rows);
    // Which sampled rows each particle may have to be in: a table of cells of size r_max, each
    // sampled row entered in the 27 cells around its own, so a particle looks up its own cell
    // only. Cell coordinates saturate far out (only more candidates, each tested exactly).
    using Cell = std::array<int64_t, 3>;
    const auto cell = [r_max](const Eigen::Vector3d& p) {
        Cell c;
        for (int a = 0; a < 3; ++a)
            c[static_cast<std::size_t>(a)] =
                static_cast<int64_t>(std::clamp(std::floor(p[a] / r_max), -1e6, 1e6));
        return c;
    };
    const auto key = [](const Cell& c) {
        uint64_t k = 0;
        for (int64_t v : c)
            k = k * 2000003ULL + static_cast<uint64_t>(v + 1000001);
        return k;
    };
    std::vector<std::pair<uint64_t, uint32_t>> table; // (cell, sampled row), sorted
    table.reserve(rows.size() * 27);
    for (std::size_t s = 0; s < rows.size(); ++s) {
        const Cell c = cell(rows[s].x);
        for (int64_t dx = -1; dx <= 1; ++dx)
            for (int64_t dy = -1; dy <= 1; ++dy)
                for (int64_t dz = -1; dz <= 1; ++dz)
                    table.push_back(
                        {key({c[0] + dx, c[1] + dy, c[2] + dz}), static_cast<uint32_t>(s)});
    }
    std::sort(table.begin(), table.end());

    const std::size_t n = f.total();
    for (std::size_t j = 0; j < n; ++j) {
        const Eigen::Vector3d xj = f.position.vec3(j);
        const uint64_t c = key(cell(xj));
        for (auto it = std::lower_bound(table.begin(), table.end(), std::make_pair(c, uint32_t{0}));
             it != table.end() && it->first == c; ++it) {
            const SampledRow& row = rows[it->second];
            if (row.i == j) continue;
            const double d2 = (xj - row.x).squaredNorm();
            const double r = row.r - edge_slack(f, row.r, row.x, xj);
            if (!(r > 0.0) || d2 > r * r) continue;
            if (!std::binary_search(row.listed.begin(), row.listed.end(), static_cast<uint32_t>(j)))
                fail_missing(f, o, row.i, j, std::sqrt(d2), rows.size());
        }
    }

    if (f.neighbour_half) return; // both directions are one row once expanded
    for (const SampledRow& row : rows) {
        int looked = 0;
        for (uint32_t j : row.listed) {
            if (looked == 8) break;
            if (j == row.i || j >= f.count) continue;
            const Eigen::Vector3d xj = f.position.vec3(j);
            const double rj = o.neighbour_radius * f.h(j);
            const double r = rj - edge_slack(f, rj, row.x, xj);
            const double d2 = (xj - row.x).squaredNorm();
            if (!(r > 0.0) || d2 > r * r) continue;
            ++looked;
            if (!row_lists(f, j, row.i)) {
                std::ostringstream s;
                s << array_label("neighbour_indices") << ": the row of particle " << j
                  << " misses particle " << row.i << " at distance " << std::sqrt(d2) / f.h(j)
                  << " h_" << j << ", whose row lists " << j
                  << " (a row must list every particle within " << o.neighbour_radius
                  << " h_i; a half list, each pair once, needs neighbour_half)";
                fail(s.str());
            }
        }
    }
}

// The exact position as a hash key; -0 and +0 are one position.
uint64_t position_key(const Eigen::Vector3d& p) {
    uint64_t h = 0;
    for (int c = 0; c < 3; ++c) {
        const double v = p[c] + 0.0;
        uint64_t bits;
        std::memcpy(&bits, &v, sizeof bits);
        h = splitmix64(h ^ bits);
    }
    return h;
}

// Ghosts are other ranks' particles: one at the exact position of an owned particle or of
// another ghost is a second copy of one particle. An open-addressing table of the ghosts'
// positions, probed by the owned particles (linear in the particle count).
void check_distinct_ghosts(const ParticleFrame& f) {
    if (f.ghost_count == 0) return;
    constexpr uint32_t empty = std::numeric_limits<uint32_t>::max();
    std::size_t capacity = 16;
    while (capacity < 2 * f.ghost_count)
        capacity *= 2;
    const uint64_t mask = capacity - 1;
    std::vector<std::pair<uint64_t, uint32_t>> table(capacity, {0, empty});
    for (std::size_t j = f.count; j < f.total(); ++j) {
        const Eigen::Vector3d p = f.position.vec3(j);
        const uint64_t key = position_key(p);
        uint64_t s = key & mask;
        for (; table[s].second != empty; s = (s + 1) & mask)
            if (table[s].first == key && f.position.vec3(table[s].second) == p) {
                std::ostringstream m;
                m << array_label("position") << ": ghosts at index " << table[s].second << " and "
                  << j
                  << " have the same position (each ghost must be a distinct particle of "
                     "another rank)";
                fail(m.str());
            }
        table[s] = {key, static_cast<uint32_t>(j)};
    }
    for (std::size_t i = 0; i < f.count; ++i) {
        const Eigen::Vector3d p = f.position.vec3(i);
        const uint64_t key = position_key(p);
        for (uint64_t s = key & mask; table[s].second != empty; s = (s + 1) & mask)
            if (table[s].first == key && f.position.vec3(table[s].second) == p) {
                std::ostringstream m;
                m << array_label("position") << ": ghost at index " << table[s].second
                  << " has the exact position of owned particle " << i
                  << " (ghosts are copies of other ranks' particles; a copy of an owned one "
                     "would be counted twice)";
                fail(m.str());
            }
    }
}

// How messages name a scalar field of the frame: its ParticleFrame name, or the caller's name
// after the prefix ("frame->neighbour_radius" for neighbour_radius_h).
std::string field_label(const std::string& name, const std::string& prefixed_name = "") {
    if (array_prefix == nullptr) return name;
    return *array_prefix + (prefixed_name.empty() ? name : prefixed_name);
}

void check_integer_type(const ArrayView& v, const char* name, bool int64_allowed) {
    if (v.empty() || v.type == ScalarType::Int32 || (int64_allowed && v.type == ScalarType::Int64))
        return;
    fail(array_label(name) +
         (int64_allowed ? " must hold int32 or int64 values, not "
                        : " must hold int32 values, not ") +
         (v.type == ScalarType::Float32   ? "float32"
          : v.type == ScalarType::Float64 ? "float64"
                                          : "int64"));
}

void check_length(double v, const std::string& name, const char* what) {
    if (v >= 0.0 && std::isfinite(v)) return;
    std::ostringstream s;
    s << name << " is " << v << ", must be finite and >= 0 (" << what << "; 0 = unknown)";
    fail(s.str());
}

// Where the solver's ghosts come from: owners inside the communicator, never this rank except
// for periodic images (a ghost of this rank that is no image is a second copy of an owned
// particle), flags 0 or 1. Ghost arrays describe ghosts only: ignored without ghosts.
void check_ghosts(const ParticleFrame& f, const ValidateOptions& o) {
    check_length(f.ghost_width, field_label("ghost_width"), "length units");
    if (f.ghost_count == 0) return;
    const bool owners = !f.ghost_owner.empty();
    if (owners != !f.ghost_owner_index.empty())
        fail(array_label(owners ? "ghost_owner_index" : "ghost_owner") + " is null but " +
             array_label(owners ? "ghost_owner" : "ghost_owner_index") +
             " is given; give both or neither");
    check_view(f.ghost_owner, "ghost_owner", 1, f.ghost_count, false);
    check_view(f.ghost_owner_index, "ghost_owner_index", 1, f.ghost_count, false);
    check_view(f.ghost_periodic, "ghost_periodic", 1, f.ghost_count, false);
    check_integer_type(f.ghost_owner, "ghost_owner", false);
    check_integer_type(f.ghost_owner_index, "ghost_owner_index", true);
    check_integer_type(f.ghost_periodic, "ghost_periodic", false);
    auto which = [&](std::size_t g) {
        std::ostringstream s;
        s << "ghost " << g << " (frame index " << f.count + g << ")";
        return s.str();
    };
    for (std::size_t g = 0; g < f.ghost_count; ++g) {
        const int64_t periodic = f.ghost_periodic.empty() ? 0 : f.ghost_periodic.get_int(g);
        if (periodic != 0 && periodic != 1) {
            std::ostringstream s;
            s << array_label("ghost_periodic") << " is " << periodic << " at " << which(g)
              << ", must be 0 or 1";
            fail(s.str());
        }
        if (!owners) continue;
        const int64_t owner = f.ghost_owner.get_int(g);
        if (owner < 0 || owner >= o.ranks) {
            std::ostringstream s;
            s << array_label("ghost_owner") << " is rank " << owner << " at " << which(g)
              << ", outside 0.." << o.ranks - 1 << " (the communicator has " << o.ranks
              << (o.ranks == 1 ? " rank)" : " ranks)");
            fail(s.str());
        }
        // Only the owner knows how many particles it owns: an index beyond them is found by
        // the distributed preprocessing when it asks the owner (lib/parallel), not here.
        const int64_t index = f.ghost_owner_index.get_int(g);
        if (index < 0) {
            std::ostringstream s;
            s << array_label("ghost_owner_index") << " is " << index << " at " << which(g)
              << ", must be >= 0 (an index among the owner's owned particles)";
            fail(s.str());
        }
        if (owner == o.rank && periodic == 0) {
            std::ostringstream s;
            s << array_label("ghost_owner") << ": " << which(g) << " is owned by this rank ("
              << o.rank << ") but is not marked periodic (" << array_label("ghost_periodic")
              << "): a ghost is a copy of another rank's particle or a periodic image, else it "
                 "is counted twice";
            fail(s.str());
        }
    }
}

// Global ids (particle_id): int64, >= 0, distinct among this rank's owned particles. A ghost
// with the id of an owned particle of this rank is a periodic image (marked, with several
// ranks); at one rank every ghost is one, so its id must be an owned particle's. What only other
// ranks know (an id no rank owns, an id owned twice over ranks) is checked where the ranks
// resolve the owners (lib/parallel/ghost_ids.cpp), with the same messages.
void check_particle_ids(const ParticleFrame& f, const ValidateOptions& o) {
    if (f.particle_id.empty()) return;
    check_view(f.particle_id, "particle_id", 1, f.total(), false);
    if (f.particle_id.type != ScalarType::Int64)
        fail(array_label("particle_id") + " must hold int64 values, not " +
             (f.particle_id.type == ScalarType::Int32     ? "int32"
              : f.particle_id.type == ScalarType::Float32 ? "float32"
                                                          : "float64"));
    std::unordered_map<int64_t, std::size_t> owned;
    owned.reserve(f.count);
    for (std::size_t i = 0; i < f.total(); ++i) {
        const int64_t id = f.particle_id.get_int(i);
        const bool ghost = i >= f.count;
        auto said = [&] { // the start of a message about element i
            return array_label("particle_id") + " is " + std::to_string(id) + " at " +
                   (ghost ? "ghost " + std::to_string(i - f.count) + " (frame index " +
                                std::to_string(i) + ")"
                          : "particle " + std::to_string(i));
        };
        if (id < 0) fail(said() + ", must be >= 0 (a global particle id)");
        if (!ghost) {
            const auto [at, fresh] = owned.emplace(id, i);
            if (!fresh)
                fail(said() + ", the id of owned particle " + std::to_string(at->second) +
                     " too: ids are distinct over all ranks' owned particles");
            continue;
        }
        const bool periodic =
            !f.ghost_periodic.empty() && f.ghost_periodic.get_int(i - f.count) != 0;
        const auto at = owned.find(id);
        if (o.ranks > 1 && at != owned.end() && !periodic && f.ghost_owner.empty())
            fail(said() + ", the id of owned particle " + std::to_string(at->second) +
                 " of this rank (" + std::to_string(o.rank) + "), but is not marked periodic (" +
                 array_label("ghost_periodic") +
                 "): a ghost is a copy of another rank's particle or a periodic image, else it "
                 "is counted twice");
        if (o.ranks == 1 && at == owned.end())
            fail(said() + ", but no rank owns a particle with that id (at one rank every ghost "
                           "is a periodic image of an owned particle)");
    }
}

// The colour-mapped attribute: present, and every value (vectors: every component and the
// magnitude) finite and representable as float, so that the colour range is finite.
void check_colour_attribute(const ParticleFrame& f, const std::string& name) {
    const std::size_t n = f.total();
    if (n == 0) return; // an empty rank passes no arrays
    const NamedArray* a = f.find_attribute(name);
    if (a == nullptr) {
        std::string names;
        for (const NamedArray& b : f.attributes)
            names += (names.empty() ? "'" : ", '") + b.name + "'";
        fail("color_by attribute '" + name + "' is not among the frame's attributes (" +
             (names.empty() ? std::string("none given") : names) + ")");
    }
    for (std::size_t i = 0; i < n; ++i) {
        double sq = 0.0;
        for (int c = 0; c < a->view.components; ++c) {
            const double v = a->view.get(i, c);
            sq += v * v;
            if (!std::isfinite(v) || std::abs(v) > FLT_MAX || !std::isfinite(sq) ||
                (a->view.components > 1 && std::sqrt(sq) > FLT_MAX)) {
                std::ostringstream s;
                s << "attribute '" << a->name << "' (colour mapped) has "
                  << (std::isfinite(v) ? "a value beyond float range " : "a non-finite value ") << v
                  << " at index " << i << " (component " << c << ")";
                fail(s.str());
            }
        }
    }
}

} // namespace

const NamedArray* ParticleFrame::find_attribute(const std::string& name) const {
    for (const auto& a : attributes)
        if (iequals(a.name, name)) return &a;
    return nullptr;
}

void validate(const ParticleFrame& f, const ValidateOptions& options) {
    struct Naming {
        explicit Naming(const std::string& prefix) {
            array_prefix = prefix.empty() ? nullptr : &prefix;
        }
        ~Naming() { array_prefix = nullptr; }
    } naming(options.array_prefix);
    const std::size_t n = f.total();
    check_view(f.position, "position", 3, n, true);
    check_view(f.velocity, "velocity", 3, n, false);
    check_view(f.smoothing_length, "smoothing_length", 1, n, false);
    check_view(f.kind, "kind", 1, n, false);
    if (f.smoothing_length.empty() && n > 0) {
        if (!(f.constant_h > 0.0) || !std::isfinite(f.constant_h)) {
            std::ostringstream s;
            s << "no smoothing_length array and constant h = " << f.constant_h
              << " is not a positive finite number";
            fail(s.str());
        }
        if (!h_representable(f.constant_h)) {
            std::ostringstream s;
            s << "constant h = " << f.constant_h << h_range_text;
            fail(s.str());
        }
    }
    check_finite(f.position, "position", n);
    check_finite(f.velocity, "velocity", n);
    if (!f.smoothing_length.empty())
        for (std::size_t i = 0; i < n; ++i) {
            const double h = f.smoothing_length.get(i);
            if (!(h > 0.0) || !std::isfinite(h)) {
                std::ostringstream s;
                s << array_label("smoothing_length") << " has h = " << h << " at index " << i
                  << " (must be positive and finite)";
                fail(s.str());
            }
            if (!h_representable(h)) {
                std::ostringstream s;
                s << array_label("smoothing_length") << " has h = " << h << " at index " << i
                  << h_range_text;
                fail(s.str());
            }
        }
    if (!f.kind.empty())
        for (std::size_t i = 0; i < n; ++i) {
            const int64_t k = f.kind.get_int(i);
            if (k < 0 || k > 3) {
                std::ostringstream s;
                s << array_label("kind") << " has code " << k << " at index " << i
                  << " (0 inner, 1 isolated, 2 wall, 3 free surface)";
                fail(s.str());
            }
        }
    for (const auto& a : f.attributes) {
        const std::string name = "attribute '" + a.name + "'";
        if (a.view.data == nullptr && n > 0) fail(name + " is null");
        if (a.view.components < 1 || a.view.components > 4)
            fail(name + " must have 1 to 4 components");
        check_view(a.view, name.c_str(), a.view.components, n, true);
    }
    if (options.ranks < 1 || options.rank < 0 || options.rank >= options.ranks) {
        std::ostringstream s;
        s << "ValidateOptions: rank " << options.rank << " of " << options.ranks
          << " ranks is not a rank of a communicator";
        fail(s.str());
    }
    check_length(f.neighbour_radius_h, field_label("neighbour_radius_h", "neighbour_radius"),
                 "units of h_i");
    const bool has_off = !f.neighbour_offsets.empty(), has_idx = !f.neighbour_indices.empty();
    if (has_off != has_idx)
        fail("neighbour lists need both 'neighbour_offsets' and 'neighbour_indices'");
    if (has_off) {
        check_view(f.neighbour_offsets, "neighbour_offsets", 1, n, true);
        check_view(f.neighbour_indices, "neighbour_indices", 1, n, true);
        int64_t prev = f.neighbour_offsets.get_int(0);
        if (prev != 0) fail(array_label("neighbour_offsets") + " must start at 0");
        for (std::size_t i = 1; i <= f.count; ++i) {
            const int64_t o = f.neighbour_offsets.get_int(i);
            if (o < prev) {
                std::ostringstream s;
                s << array_label("neighbour_offsets") << " decreases at index " << i;
                fail(s.str());
            }
            prev = o;
        }
        if (f.neighbour_radius_h > 0.0 && f.neighbour_radius_h < options.neighbour_radius) {
            std::ostringstream s;
            s << "the neighbour lists were built for " << f.neighbour_radius_h
              << " h, fluidray needs " << options.neighbour_radius << " h ("
              << field_label("neighbour_radius_h", "neighbour_radius")
              << "; rows must hold every particle within " << options.neighbour_radius << " h_i)";
            fail(s.str());
        }
        check_rows_indices(f);
        check_rows_complete(f, options);
    }
    check_ghosts(f, options);
    check_particle_ids(f, options);
    if (options.distinct_ghosts) check_distinct_ghosts(f);
    if (!options.color_by.empty()) check_colour_attribute(f, options.color_by);
}

} // namespace fluidray
