// numpy arrays -> the library's strided views (fluidray::ParticleFrame), without a copy whenever
// the library can read the array as it is.
#pragma once
#include "fluidray/frame.hpp"
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <string>
#include <vector>

namespace fluidray::python {

namespace py = pybind11;

// A ParticleFrame of views into numpy arrays, plus the arrays themselves (kept alive for as long
// as the frame is used) and which inputs had to be copied first.
struct NumpyFrame {
    ParticleFrame frame;
    std::vector<py::object> keep;
    // Per input ("position", "velocity", "h", "kind", "attribute 'NAME'"): true when it was
    // converted or made contiguous first (another dtype, byte order, components not adjacent,
    // a stride the library cannot take: zero, negative or overlapping).
    std::vector<std::pair<std::string, bool>> copied;
};

// Builds the frame from preprocess()'s arguments; throws py::value_error on a bad shape, a
// non-numeric dtype or mismatched lengths. Values (NaN, h <= 0, kind codes) are left to
// fluidray::validate, which names the array and the index.
NumpyFrame numpy_frame(const py::object& positions, const py::object& h,
                       const py::object& velocities, const py::object& kinds,
                       const py::object& attributes);

} // namespace fluidray::python
