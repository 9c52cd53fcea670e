// Wavefront OBJ reader for static scene geometry: vertices and faces only.
#include "fluidray/error.hpp"
#include "fluidray/io.hpp"
#include "io/readers.hpp"
#include "io/source.hpp"
#include <charconv>
#include <cmath>

namespace fluidray {

namespace detail {

TriangleMesh read_obj(Source s) {
    TriangleMesh mesh;
    std::size_t line_no = 0;
    std::vector<std::string_view> t;
    auto fail = [&](const std::string& m) { s.fail("line " + std::to_string(line_no) + ": " + m); };
    while (!s.at_end()) {
        const std::string_view l = s.line();
        ++line_no;
        split_words(l, t);
        if (t.empty() || t[0].front() == '#') continue;
        if (t[0] == "v") {
            if (t.size() < 4) fail("a vertex needs x y z");
            // The mesh is single precision: 1e300 would become inf there, so the float is checked.
            float c[3];
            for (int k = 0; k < 3; ++k) {
                const std::string_view w = t[static_cast<std::size_t>(k) + 1];
                double d = 0.0;
                if (!parse_number(w, d) || !std::isfinite(static_cast<float>(d)))
                    fail("vertex coordinate '" + std::string(w.substr(0, 40)) +
                         "' is not a finite single-precision number");
                c[k] = static_cast<float>(d);
            }
            mesh.vertices.emplace_back(c[0], c[1], c[2]);
        } else if (t[0] == "f") {
            if (t.size() < 4) fail("a face needs at least 3 vertices");
            std::vector<uint32_t> face;
            for (std::size_t k = 1; k < t.size(); ++k) {
                // Only the vertex index (before any '/') matters.
                const std::string_view ref = t[k].substr(0, t[k].find('/'));
                long long idx = 0;
                const auto r = std::from_chars(ref.data(), ref.data() + ref.size(), idx);
                if (r.ec != std::errc() || r.ptr != ref.data() + ref.size() || idx == 0)
                    fail("bad face vertex '" + std::string(t[k]) + "'");
                const long long n = static_cast<long long>(mesh.vertices.size());
                const long long i = idx > 0 ? idx - 1 : n + idx;
                if (i < 0 || i >= n)
                    fail("face vertex " + std::to_string(idx) + " is out of range (" +
                         std::to_string(n) + " vertices so far)");
                face.push_back(static_cast<uint32_t>(i));
            }
            for (std::size_t k = 1; k + 1 < face.size(); ++k)
                mesh.indices.insert(mesh.indices.end(), {face[0], face[k], face[k + 1]});
        }
    }
    if (mesh.indices.empty()) s.fail("no faces");
    return mesh;
}

} // namespace detail

TriangleMesh read_obj(const std::string& path) {
    return detail::read_obj(detail::Source(path));
}

} // namespace fluidray
