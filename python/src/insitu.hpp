// fluidray._core.InSitu: the C ABI's context (include/fluidray/fluidray.h) for Python solvers,
// so that every N steps, out_dir, the frame server and asynchronous frames behave exactly as
// for a C, C++ or Fortran solver.
#pragma once
#include <pybind11/pybind11.h>
#include <string>

namespace fluidray::python {

// A failed C ABI call: its fluidray_status and the library's message (the module's translator
// raises ValueError for FLUIDRAY_ERROR_INVALID_ARGUMENT, fluidray.Error otherwise).
struct StatusError {
    int status;
    std::string message;
};

void bind_insitu(pybind11::module_& m);

} // namespace fluidray::python
