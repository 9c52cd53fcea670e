# fluidray — in-situ direct ray tracing of particle-based fluid surfaces.
cmake_minimum_required(VERSION 3.20)
project(fluidray VERSION 0.6.0 LANGUAGES C CXX)

# API version: the C++/C interface as seen in the headers; ABI version: the shared
# library's binary interface (its SONAME). Bump them separately.
set(FLUIDRAY_API_VERSION_MAJOR 0)
set(FLUIDRAY_API_VERSION_MINOR 6)
set(FLUIDRAY_API_VERSION_PATCH 0)
set(FLUIDRAY_ABI_VERSION 2)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(FLUIDRAY_BUILD_TESTS "Build the tests" ON)
option(FLUIDRAY_BUILD_BENCH "Build the benchmarks" ON)
option(FLUIDRAY_BUILD_APPS "Build the command-line programs" ON)
option(FLUIDRAY_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(FLUIDRAY_NATIVE "Optimise for the build machine (-march=native)" OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_C_STANDARD 99)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

add_compile_options(-Wall -Wextra)
# No FMA contraction, with every compiler and target: GCC contracts a * b + c across statements
# by default (-ffp-contract=fast, C++ too), clang within one expression (=on), so with FMA in
# the target (-march=native, FLUIDRAY_NATIVE) the two builds round differently, and the
# renderer's packet path (SSE intrinsics) no longer matches its scalar path bit for bit
# (clang -march=native: 209 of 2573 test rays differed). On the default x86-64 target there is
# no FMA instruction and the flag changes no code (docs/TESTING.md, ThreadSanitizer).
add_compile_options(-ffp-contract=off)
if(FLUIDRAY_NATIVE)
  add_compile_options(-march=native)
endif()
if(FLUIDRAY_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
# Sanitizer builds with clang (docs/TESTING.md): the libFuzzer targets of tests/fuzz with
# ASan + UBSan, and ThreadSanitizer with clang's OpenMP runtime (libgomp is not instrumented).
# clang links sanitizer runtimes into executables only, so shared libraries are linked
# without --no-undefined there (FLUIDRAY_SANITIZER_IN_EXE) and resolve them when loaded.
option(FLUIDRAY_FUZZ "Build the libFuzzer targets of tests/fuzz (needs clang)" OFF)
option(FLUIDRAY_TSAN "Build with ThreadSanitizer (needs clang and libomp)" OFF)
if(FLUIDRAY_FUZZ OR FLUIDRAY_TSAN)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "FLUIDRAY_FUZZ and FLUIDRAY_TSAN need clang: -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++")
  endif()
  if(FLUIDRAY_FUZZ AND FLUIDRAY_TSAN)
    message(FATAL_ERROR "FLUIDRAY_FUZZ (ASan) and FLUIDRAY_TSAN cannot be combined")
  endif()
  set(FLUIDRAY_SANITIZER_IN_EXE ON)
endif()
if(FLUIDRAY_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(FLUIDRAY_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

# --- dependencies (Debian packages; see SPEC.md) ---
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(embree 3 REQUIRED)
find_package(libcuckoo REQUIRED)
find_package(OpenMP REQUIRED)
find_package(MPI REQUIRED COMPONENTS C CXX)
find_package(cppzmq REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
# OpenImageIO's Debian CMake config is broken; pkg-config works.
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)

add_subdirectory(lib)
add_subdirectory(server) # linked into libfluidray
add_subdirectory(adaptor)
if(FLUIDRAY_BUILD_APPS)
  add_subdirectory(apps)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/client/CMakeLists.txt)
    add_subdirectory(client)
  endif()
endif()
if(FLUIDRAY_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(FLUIDRAY_BUILD_BENCH)
  add_subdirectory(bench)
endif()

include(cmake/install.cmake)
