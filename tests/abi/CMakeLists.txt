# ABI tests (label abi): exported symbols, ABI pins, a plain-C99 solver, misuse, the stub
# backend, the Fortran module, and the 2-rank image against the 1-rank image.
if(NOT TARGET fluidray_stub)
  return()
endif()
set(_abi_libs fluidray_stub)
if(TARGET fluidray)
  list(APPEND _abi_libs fluidray)
endif()

# fluidray_abi_test(name [UNIT] [property value ...]); UNIT also labels the test unit, so that
# scripts/test's sanitizer pass (ctest -L unit) runs it.
function(fluidray_abi_test name)
  set(labels abi)
  set(props ${ARGN})
  if(props)
    list(GET props 0 first)
    if(first STREQUAL "UNIT")
      list(APPEND labels unit)
      list(REMOVE_AT props 0)
    endif()
  endif()
  set_tests_properties(${name} PROPERTIES LABELS "${labels}" TIMEOUT 300 ${props})
endfunction()

# Strict C99: the header (and the tests' helper) must be plain, warning-free C.
set(_c99_flags -std=c99 -pedantic -Wall -Wextra -Werror)

foreach(lib ${_abi_libs})
  # Only the fluidray_* C ABI is exported, exactly the checked-in list.
  add_test(NAME abi.symbols.${lib}
    COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DLIB=$<TARGET_FILE:${lib}>
            -DEXPECTED=${CMAKE_CURRENT_SOURCE_DIR}/exported_symbols.txt
            -P ${CMAKE_CURRENT_SOURCE_DIR}/symbols.cmake)
  fluidray_abi_test(abi.symbols.${lib})

  add_executable(abi_pins_${lib} abi_pins.cpp)
  target_link_libraries(abi_pins_${lib} PRIVATE ${lib} fluidray_core)
  add_test(NAME abi.pins.${lib} COMMAND abi_pins_${lib})
  fluidray_abi_test(abi.pins.${lib})

  add_executable(abi_c99_frame_${lib} c99_frame.c)
  target_compile_options(abi_c99_frame_${lib} PRIVATE ${_c99_flags})
  set_target_properties(abi_c99_frame_${lib} PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)
  target_link_libraries(abi_c99_frame_${lib} PRIVATE ${lib} MPI::MPI_C m)
  add_test(NAME abi.c99_frame.${lib}
    COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_FLAGS} -np 1 $<TARGET_FILE:abi_c99_frame_${lib}>
            ${CMAKE_CURRENT_BINARY_DIR}/c99_out_${lib})
  fluidray_abi_test(abi.c99_frame.${lib})

  add_executable(abi_misuse_${lib} misuse.cpp $<TARGET_OBJECTS:fluidray_catch_main>)
  target_link_libraries(abi_misuse_${lib} PRIVATE ${lib} Catch2::Catch2)
  if(lib STREQUAL "fluidray_stub")
    target_compile_definitions(abi_misuse_${lib} PRIVATE FLUIDRAY_TEST_STUB)
  endif()
  add_test(NAME abi.misuse.${lib} COMMAND abi_misuse_${lib})
  fluidray_abi_test(abi.misuse.${lib} UNIT)
endforeach()

add_executable(abi_stub stub.c)
target_compile_options(abi_stub PRIVATE ${_c99_flags})
set_target_properties(abi_stub PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)
target_link_libraries(abi_stub PRIVATE fluidray_stub m)
add_test(NAME abi.stub COMMAND abi_stub)
fluidray_abi_test(abi.stub UNIT)

# Fortran: the shipped module and a program compiled with mpifort at test time. Both the
# wrapper and the compiler under it are required (scripts/setup installs gfortran): a missing
# one stops the configure with its name rather than skipping the tests.
find_program(FLUIDRAY_MPIFORT NAMES mpifort mpif90 REQUIRED)
find_program(FLUIDRAY_GFORTRAN NAMES gfortran REQUIRED)
# A sanitized libfluidray needs the sanitizer runtimes in the program itself (first in the
# library list), so the Fortran program is compiled with the same -fsanitize flags.
set(_fortran_flags "")
if(FLUIDRAY_SANITIZE)
  set(_fortran_flags -fsanitize=address,undefined)
endif()
foreach(lib ${_abi_libs})
  add_test(NAME abi.fortran.${lib}
    COMMAND ${CMAKE_COMMAND} -DFC=${FLUIDRAY_MPIFORT} "-DFFLAGS=${_fortran_flags}"
            -DMODULE=${PROJECT_SOURCE_DIR}/include/fluidray/fluidray.f90
            -DPROGRAM=${CMAKE_CURRENT_SOURCE_DIR}/fortran_frame.f90
            -DLIBDIR=$<TARGET_FILE_DIR:${lib}> -DLIB=${lib}
            -DWORK=${CMAKE_CURRENT_BINARY_DIR}/fortran_${lib}
            -DMPIEXEC=${MPIEXEC_EXECUTABLE} "-DMPIEXEC_FLAGS=${MPIEXEC_FLAGS}"
            -P ${CMAKE_CURRENT_SOURCE_DIR}/fortran.cmake)
  fluidray_abi_test(abi.fortran.${lib})
  if(FLUIDRAY_SANITIZE)
    # Memory errors are still checked; leak checking is off for this one program because
    # OpenMPI's Fortran bindings (libmpi_usempi*, plugins without symbols) leak at exit in
    # ways no suppression can name. The C tests check fluidray's own leaks.
    set_tests_properties(abi.fortran.${lib} PROPERTIES
      ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1")
  endif()
endforeach()

# The K-rank image equals the 1-rank image, pixel for pixel.
if(TARGET fluidray)
  add_executable(abi_mpi_image mpi_image.c)
  target_compile_options(abi_mpi_image PRIVATE ${_c99_flags})
  set_target_properties(abi_mpi_image PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)
  target_link_libraries(abi_mpi_image PRIVATE fluidray MPI::MPI_C m)
  # Both distributions (config.distribution, the program's argument): per-rank halos (what
  # auto picks with several ranks, empty ranks included) and the gather-everything baseline.
  foreach(np 2 3)
    foreach(dist halo gather)
      add_test(NAME abi.mpi_image.np${np}.${dist}
        COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_FLAGS} -np ${np}
                $<TARGET_FILE:abi_mpi_image> ${dist})
      fluidray_abi_test(abi.mpi_image.np${np}.${dist} PROCESSORS 2)
    endforeach()
  endforeach()
endif()

# Inputs nobody had tried (issue 7) and the seeded fuzz of the frame call (issue 13), through
# the public header against the real library; labelled unit too, so the sanitizer pass runs
# them.
if(TARGET fluidray)
  add_executable(abi_inputs inputs.cpp $<TARGET_OBJECTS:fluidray_catch_main>)
  target_link_libraries(abi_inputs PRIVATE fluidray Catch2::Catch2 OpenMP::OpenMP_CXX)
  add_test(NAME abi.inputs COMMAND abi_inputs)
  fluidray_abi_test(abi.inputs UNIT)
endif()
# The fuzz also runs against the stub, which must refuse exactly what the library refuses.
foreach(lib ${_abi_libs})
  add_executable(abi_frame_fuzz_${lib} frame_fuzz.cpp $<TARGET_OBJECTS:fluidray_catch_main>)
  target_link_libraries(abi_frame_fuzz_${lib} PRIVATE ${lib} Catch2::Catch2)
  if(lib STREQUAL "fluidray_stub")
    target_compile_definitions(abi_frame_fuzz_${lib} PRIVATE FLUIDRAY_TEST_STUB)
  endif()
  add_test(NAME abi.frame_fuzz.${lib} COMMAND abi_frame_fuzz_${lib})
  fluidray_abi_test(abi.frame_fuzz.${lib} UNIT)
endforeach()

# Frames without particles on every rank and coincident particles split over the ranks (1 and
# 2 ranks, both distributions).
if(TARGET fluidray)
  add_executable(abi_mpi_inputs mpi_inputs.c)
  target_compile_options(abi_mpi_inputs PRIVATE ${_c99_flags})
  set_target_properties(abi_mpi_inputs PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)
  target_link_libraries(abi_mpi_inputs PRIVATE fluidray MPI::MPI_C m)
  foreach(np 1 2)
    foreach(dist auto gather)
      add_test(NAME abi.mpi_inputs.np${np}.${dist}
        COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_FLAGS} -np ${np}
                $<TARGET_FILE:abi_mpi_inputs> ${dist})
      fluidray_abi_test(abi.mpi_inputs.np${np}.${dist} UNIT PROCESSORS ${np})
    endforeach()
  endforeach()
endif()

# The live service through the ABI (issue 8): a served context, server errors at creation, and
# asynchronous frames with one rank (abi.serve) and two (abi.mpi_async.*: refused without
# MPI_THREAD_MULTIPLE, the synchronous image with it).
if(TARGET fluidray)
  add_executable(abi_serve serve.cpp $<TARGET_OBJECTS:fluidray_catch_main>)
  target_link_libraries(abi_serve PRIVATE fluidray Catch2::Catch2)
  add_test(NAME abi.serve COMMAND abi_serve)
  fluidray_abi_test(abi.serve UNIT)

  add_executable(abi_mpi_async mpi_async.c)
  target_compile_options(abi_mpi_async PRIVATE ${_c99_flags})
  set_target_properties(abi_mpi_async PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)
  target_link_libraries(abi_mpi_async PRIVATE fluidray MPI::MPI_C m)
  foreach(threads single multiple)
    add_test(NAME abi.mpi_async.${threads}
      COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_FLAGS} -np 2 $<TARGET_FILE:abi_mpi_async> ${threads})
    fluidray_abi_test(abi.mpi_async.${threads} UNIT PROCESSORS 2)
  endforeach()
endif()
