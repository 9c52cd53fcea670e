// read_particles(): dispatch by extension, assignment of the file's arrays to roles by name,
// and the zero-copy ParticleFrame views of the result.
#include "fluidray/error.hpp"
#include "fluidray/io.hpp"
#include "io/readers.hpp"
#include "io/source.hpp"
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <sys/stat.h>

namespace fluidray {

namespace detail {

namespace {

// Accepted names (compared lower-case) of each role; the first match in this order wins.
const char* const position_names[] = {"",      "position",    "positions", "pos", "points",
                                      "point", "coordinates", "coords",    "xyz"};
const char* const velocity_names[] = {"velocity", "velocities", "vel", "v"};
const char* const h_names[] = {"h", "smoothing_length", "smoothinglength", "hsml"};
const char* const kind_names[] = {"kind"};

template <std::size_t N> bool name_in(const std::string& name, const char* const (&names)[N]) {
    for (const char* n : names)
        if (iequals(name, n)) return true;
    return false;
}

template <std::size_t N>
int find_role(const std::vector<RawArray>& arrays, const char* const (&names)[N]) {
    for (const char* n : names)
        for (std::size_t i = 0; i < arrays.size(); ++i)
            if (iequals(arrays[i].name, n)) return static_cast<int>(i);
    return -1;
}

bool is_separator(char c) {
    return c == '_' || c == ':' || c == '.' || c == ' ' || c == '-';
}

// Splits a column name into (group key, base name, component) when it looks like one
// component of a vector: "x", "vx", "velocity_x", "Points:0", "velocity[1]".
bool split_component(const std::string& name, std::string& key, std::string& base, int& comp) {
    const std::string l = lower(name);
    if (l.empty()) return false;
    std::size_t prefix_len = 0;
    const char last = l.back();
    if (last == 'x' || last == 'y' || last == 'z') {
        comp = last - 'x';
        prefix_len = l.size() - 1;
        key = l.substr(0, prefix_len) + "#xyz";
    } else if (last == ']' && l.size() >= 4 && l[l.size() - 3] == '[' &&
               (l[l.size() - 2] >= '0' && l[l.size() - 2] <= '2')) {
        comp = l[l.size() - 2] - '0';
        prefix_len = l.size() - 3;
        key = l.substr(0, prefix_len) + "#[]";
    } else if (last >= '0' && last <= '2' && l.size() >= 3 && is_separator(l[l.size() - 2])) {
        comp = last - '0';
        prefix_len = l.size() - 1;
        key = l.substr(0, prefix_len) + "#012";
    } else {
        return false;
    }
    base = name.substr(0, prefix_len);
    if (!base.empty() && is_separator(base.back())) base.pop_back();
    if (base.empty() && key.back() != 'z') return false; // "[0]" or "_1" alone: not a vector
    return true;
}

} // namespace

std::vector<ColumnGroup> group_columns(const std::vector<std::string>& names) {
    struct Triple {
        int col[3] = {-1, -1, -1};
        bool valid = true;
        std::string base;
    };
    std::map<std::string, Triple> triples;
    std::vector<std::string> keys(names.size());
    for (std::size_t i = 0; i < names.size(); ++i) {
        std::string key, base;
        int comp = 0;
        if (!split_component(names[i], key, base, comp)) continue;
        Triple& t = triples[key];
        if (t.col[comp] >= 0) t.valid = false; // the same component twice: leave as scalars
        t.col[comp] = static_cast<int>(i);
        t.base = base;
        keys[i] = key;
    }
    std::vector<ColumnGroup> out;
    std::vector<bool> emitted(names.size(), false);
    for (std::size_t i = 0; i < names.size(); ++i) {
        if (emitted[i]) continue;
        if (!keys[i].empty()) {
            const Triple& t = triples[keys[i]];
            if (t.valid && t.col[0] >= 0 && t.col[1] >= 0 && t.col[2] >= 0) {
                out.push_back({t.base, {t.col[0], t.col[1], t.col[2]}});
                for (int c : t.col)
                    emitted[static_cast<std::size_t>(c)] = true;
                continue;
            }
        }
        out.push_back({names[i], {static_cast<int>(i)}});
        emitted[i] = true;
    }
    return out;
}

RawParticles table_to_raw(const std::string& path, const std::vector<std::string>& names,
                          const std::vector<std::vector<double>>& columns) {
    const std::vector<ColumnGroup> groups = group_columns(names);
    const std::size_t rows = columns.empty() ? 0 : columns[0].size();
    RawParticles raw;
    int position_group = -1;
    for (const char* pn : position_names) {
        for (std::size_t g = 0; g < groups.size() && position_group < 0; ++g)
            if (groups[g].columns.size() == 3 && iequals(groups[g].name, pn))
                position_group = static_cast<int>(g);
        if (position_group >= 0) break;
    }
    if (position_group < 0)
        throw Error(Stage::IO, path + ": no position columns (expected x, y, z, or position_x, "
                                      "position_y, position_z, or Points:0..2)");
    for (std::size_t g = 0; g < groups.size(); ++g) {
        const ColumnGroup& grp = groups[g];
        std::vector<double> values(rows * grp.columns.size());
        for (std::size_t r = 0; r < rows; ++r)
            for (std::size_t c = 0; c < grp.columns.size(); ++c)
                values[r * grp.columns.size() + c] =
                    columns[static_cast<std::size_t>(grp.columns[c])][r];
        if (static_cast<int>(g) == position_group)
            raw.position = std::move(values);
        else
            raw.arrays.push_back(
                {grp.name, static_cast<int>(grp.columns.size()), std::move(values)});
    }
    return raw;
}

ParticleData assemble(const std::string& path, RawParticles&& raw) {
    auto fail = [&](const std::string& m) -> void { throw Error(Stage::IO, path + ": " + m); };
    if (raw.position.size() % 3 != 0) fail("positions are not triples");
    const std::size_t n = raw.position.size() / 3;
    for (const RawArray& a : raw.arrays) {
        if (a.components < 1) fail("array '" + a.name + "' has no components");
        if (a.values.size() != n * static_cast<std::size_t>(a.components)) {
            std::ostringstream s;
            s << "mismatched array lengths: array '" << a.name << "' has "
              << a.values.size() / static_cast<std::size_t>(a.components)
              << " entries but there are " << n << " points";
            fail(s.str());
        }
    }
    ParticleData d;
    const int iv = find_role(raw.arrays, velocity_names);
    const int ih = find_role(raw.arrays, h_names);
    const int ik = find_role(raw.arrays, kind_names);
    if (iv >= 0 && raw.arrays[iv].components != 3)
        fail("array '" + raw.arrays[iv].name + "' has " +
             std::to_string(raw.arrays[iv].components) + " components; a velocity needs 3");
    if (ih >= 0 && raw.arrays[ih].components != 1)
        fail("array '" + raw.arrays[ih].name + "' has " +
             std::to_string(raw.arrays[ih].components) + " components; a smoothing length needs 1");
    if (ik >= 0 && raw.arrays[ik].components != 1)
        fail("array '" + raw.arrays[ik].name + "' has " +
             std::to_string(raw.arrays[ik].components) + " components; kind needs 1");
    if (iv >= 0) d.velocity = raw.arrays[iv].values;
    if (ih >= 0) d.smoothing_length = raw.arrays[ih].values;
    if (ik >= 0) {
        const std::vector<double>& k = raw.arrays[ik].values;
        d.kind.resize(n);
        for (std::size_t i = 0; i < n; ++i) {
            // Non-integral codes cannot be a kind; out-of-range integers are left to validate().
            if (!(std::abs(k[i]) < 1e9) || k[i] != std::floor(k[i])) {
                std::ostringstream s;
                s << "array '" << raw.arrays[ik].name << "' has non-integer kind " << k[i]
                  << " at index " << i;
                fail(s.str());
            }
            d.kind[i] = static_cast<int32_t>(k[i]);
        }
    }
    // Every array is also an attribute for colour mapping (vectors by magnitude), so that
    // e.g. --color-by velocity works.
    for (RawArray& a : raw.arrays) {
        if (a.components == 1) {
            d.attributes.push_back(std::move(a.values));
        } else {
            std::vector<double> mag(n);
            const std::size_t c = static_cast<std::size_t>(a.components);
            for (std::size_t i = 0; i < n; ++i) {
                double s = 0.0;
                for (std::size_t j = 0; j < c; ++j)
                    s += a.values[i * c + j] * a.values[i * c + j];
                mag[i] = std::sqrt(s);
            }
            d.attributes.push_back(std::move(mag));
        }
        d.attribute_names.push_back(a.name);
    }
    d.position = std::move(raw.position);
    return d;
}

} // namespace detail

ParticleFrame ParticleData::frame(double constant_h) const {
    ParticleFrame f;
    f.count = count();
    f.position = ArrayView::of(position.data(), 3);
    if (!velocity.empty()) f.velocity = ArrayView::of(velocity.data(), 3);
    if (!smoothing_length.empty()) f.smoothing_length = ArrayView::of(smoothing_length.data(), 1);
    f.constant_h = constant_h;
    if (!kind.empty()) f.kind = ArrayView::of(kind.data(), 1);
    for (std::size_t i = 0; i < attributes.size(); ++i)
        f.attributes.push_back({attribute_names[i], ArrayView::of(attributes[i].data(), 1)});
    return f;
}

ParticleData read_particles(const std::string& path) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) throw Error(Stage::IO, path + ": file not found");
    const std::size_t dot = path.find_last_of('.');
    const std::size_t slash = path.find_last_of('/');
    const std::string ext =
        (dot == std::string::npos || (slash != std::string::npos && dot < slash))
            ? ""
            : detail::lower(path.substr(dot));
    detail::RawParticles raw;
    if (ext == ".vtk")
        raw = detail::read_vtk(detail::Source(path));
    else if (ext == ".ply")
        raw = detail::read_ply(detail::Source(path));
    else if (ext == ".csv")
        raw = detail::read_csv(detail::Source(path));
    else
        throw Error(Stage::IO, path + ": unknown particle file format '" + ext +
                                   "' (expected .vtk, .ply or .csv)");
    return detail::assemble(path, std::move(raw));
}

} // namespace fluidray
