// Validation of a ParticleFrame: every problem is reported with the array and the index.
#include "fluidray/frame.hpp"
#include "fluidray/error.hpp"
#include <algorithm>
#include <cctype>
#include <cmath>
#include <sstream>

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

void check_view(const ArrayView& v, const char* name, int components, std::size_t n,
                bool required) {
    if (v.data == nullptr) {
        if (required && n > 0) {
            std::ostringstream s;
            s << "array '" << name << "' is null but the frame has " << n << " particles";
            fail(s.str());
        }
        return;
    }
    if (v.components != components) {
        std::ostringstream s;
        s << "array '" << name << "' has " << v.components << " components, expected "
          << components;
        fail(s.str());
    }
    const auto t = static_cast<int>(v.type);
    if (t < 0 || t > 3) {
        std::ostringstream s;
        s << "array '" << name << "' has unknown scalar type " << t;
        fail(s.str());
    }
    const std::ptrdiff_t min_stride = static_cast<std::ptrdiff_t>(scalar_size(v.type)) * components;
    if (v.stride != 0 && v.stride < min_stride) {
        std::ostringstream s;
        s << "array '" << name << "' has stride " << v.stride
          << " bytes, smaller than one element (" << min_stride << " bytes)";
        fail(s.str());
    }
}

void check_finite(const ArrayView& v, const char* name, std::size_t n) {
    if (v.empty()) return;
    for (std::size_t i = 0; i < n; ++i)
        for (int c = 0; c < v.components; ++c)
            if (!std::isfinite(v.get(i, c))) {
                std::ostringstream s;
                s << "array '" << name << "' has a non-finite value at index " << i
                  << " (component " << c << ")";
                fail(s.str());
            }
}

} // namespace

const NamedArray* ParticleFrame::find_attribute(const std::string& name) const {
    for (const auto& a : attributes)
        if (iequals(a.name, name)) return &a;
    return nullptr;
}

void validate(const ParticleFrame& f) {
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
    }
    check_finite(f.position, "position", n);
    check_finite(f.velocity, "velocity", n);
    if (!f.smoothing_length.empty())
        for (std::size_t i = 0; i < n; ++i) {
            const double h = f.smoothing_length.get(i);
            if (!(h > 0.0) || !std::isfinite(h)) {
                std::ostringstream s;
                s << "array 'smoothing_length' has h = " << h << " at index " << i
                  << " (must be positive and finite)";
                fail(s.str());
            }
        }
    if (!f.kind.empty())
        for (std::size_t i = 0; i < n; ++i) {
            const int64_t k = f.kind.get_int(i);
            if (k < 0 || k > 3) {
                std::ostringstream s;
                s << "array 'kind' has code " << k << " at index " << i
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
    const bool has_off = !f.neighbour_offsets.empty(), has_idx = !f.neighbour_indices.empty();
    if (has_off != has_idx)
        fail("neighbour lists need both 'neighbour_offsets' and 'neighbour_indices'");
    if (has_off) {
        check_view(f.neighbour_offsets, "neighbour_offsets", 1, n, true);
        check_view(f.neighbour_indices, "neighbour_indices", 1, n, true);
        int64_t prev = f.neighbour_offsets.get_int(0);
        if (prev != 0) fail("array 'neighbour_offsets' must start at 0");
        for (std::size_t i = 1; i <= f.count; ++i) {
            const int64_t o = f.neighbour_offsets.get_int(i);
            if (o < prev) {
                std::ostringstream s;
                s << "array 'neighbour_offsets' decreases at index " << i;
                fail(s.str());
            }
            prev = o;
        }
        for (int64_t k = 0; k < prev; ++k) {
            const int64_t j = f.neighbour_indices.get_int(static_cast<std::size_t>(k));
            if (j < 0 || static_cast<std::size_t>(j) >= n) {
                std::ostringstream s;
                s << "array 'neighbour_indices' has index " << j << " at entry " << k
                  << ", outside 0.." << (n == 0 ? 0 : n - 1);
                fail(s.str());
            }
        }
    }
}

} // namespace fluidray
