# fluidray-mock-solver: the MPI SPH dam break that renders itself in situ through the C ABI.
# Built against libfluidray when that target exists; fluidray-mock-solver-stub links the stub.
set(_mock_physics sph.cpp neighbours.cpp decomposition.cpp checksum.cpp control.cpp main.cpp)

function(fluidray_mock_solver name coupling_src backend)
  add_executable(${name} ${_mock_physics} ${coupling_src})
  # fluidray_core for the C++ API's name tables only (fluidray/names.hpp).
  target_link_libraries(${name} PRIVATE MPI::MPI_CXX OpenMP::OpenMP_CXX CLI11::CLI11 ${backend}
                        fluidray_core)
  # The C API of MPI only; OpenMPI's deprecated C++ bindings do not compile -Wextra clean.
  target_compile_definitions(${name} PRIVATE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
  if(NOT backend)
    target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/include)
  endif()
endfunction()

if(TARGET fluidray)
  fluidray_mock_solver(fluidray-mock-solver coupling.cpp fluidray)
else()
  fluidray_mock_solver(fluidray-mock-solver coupling_off.cpp "")
endif()
if(TARGET fluidray_stub)
  fluidray_mock_solver(fluidray-mock-solver-stub coupling.cpp fluidray_stub)
endif()
