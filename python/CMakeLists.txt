# fluidray._core: the pybind11 extension. It links the C++ API statically (preprocess, render:
# zero-copy ParticleFrame views) and libfluidray.so (the C ABI, for the in-situ context with the
# same semantics as a C solver's). libfluidray comes from an installed fluidray when
# find_package finds one (scripts/setup installs the Release build and points CMAKE_PREFIX_PATH
# there, so that the library is not compiled twice), else from the source tree one level up.
cmake_minimum_required(VERSION 3.20)
project(fluidray_python LANGUAGES C CXX)

find_program(CCACHE ccache)
if(CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE})
endif()

find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
# pybind11 >= 2.12, the first that reads numpy 2's dtypes and arrays (2.10, Debian's, reads them
# with numpy 1's struct layout: with numpy 2 the first render crashed). pip brings it as a build
# requirement (pyproject.toml) into its build environment; its CMake files are used, not an
# older pybind11 installed on the system.
if(NOT pybind11_DIR)
  execute_process(COMMAND ${Python_EXECUTABLE} -m pybind11 --cmakedir
                  OUTPUT_VARIABLE _pybind11_dir OUTPUT_STRIP_TRAILING_WHITESPACE
                  RESULT_VARIABLE _pybind11_found ERROR_QUIET)
  if(_pybind11_found EQUAL 0 AND IS_DIRECTORY "${_pybind11_dir}")
    set(pybind11_DIR "${_pybind11_dir}")
  endif()
endif()
find_package(pybind11 2.12 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(FATAL_ERROR "fluidray_python: pybind11 >= 2.12 is needed (numpy 2 support); pip "
                      "installs it from pyproject.toml's build requirements, or: "
                      "pip install 'pybind11>=2.12'")
endif()
message(STATUS "fluidray_python: pybind11 ${pybind11_VERSION} from ${pybind11_DIR}")

# The fluidray of this package's version (pyproject.toml takes it from ../CMakeLists.txt).
find_package(fluidray ${SKBUILD_PROJECT_VERSION} CONFIG QUIET)
if(fluidray_FOUND)
  message(STATUS "fluidray_python: using the installed fluidray in ${fluidray_DIR}")
  # The installed libfluidray.so stays where it is; the extension finds it by its path.
  set(_rpath "$ORIGIN")
  get_target_property(_fluidray_lib fluidray::fluidray IMPORTED_LOCATION_RELEASE)
  if(NOT _fluidray_lib)
    get_target_property(_fluidray_lib fluidray::fluidray IMPORTED_LOCATION_NOCONFIG)
  endif()
  if(_fluidray_lib)
    get_filename_component(_libdir "${_fluidray_lib}" DIRECTORY)
    list(APPEND _rpath "${_libdir}")
  endif()
else()
  message(STATUS "fluidray_python: building fluidray from ${CMAKE_CURRENT_SOURCE_DIR}/..")
  set(FLUIDRAY_BUILD_TESTS OFF CACHE BOOL "" FORCE)
  set(FLUIDRAY_BUILD_BENCH OFF CACHE BOOL "" FORCE)
  set(FLUIDRAY_BUILD_APPS OFF CACHE BOOL "" FORCE)
  add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/.. fluidray EXCLUDE_FROM_ALL)
  add_library(fluidray::fluidray_cxx ALIAS fluidray_cxx)
  # libfluidray.so.2 goes into the package folder, next to the extension.
  install(FILES $<TARGET_FILE:fluidray> $<TARGET_SONAME_FILE:fluidray>
          DESTINATION fluidray COMPONENT fluidray_python)
  set(_rpath "$ORIGIN")
endif()

pybind11_add_module(_core MODULE src/module.cpp src/arrays.cpp src/insitu.cpp)
target_compile_features(_core PRIVATE cxx_std_17)
target_compile_options(_core PRIVATE -Wall -Wextra)
target_link_libraries(_core PRIVATE fluidray::fluidray_cxx fluidray::fluidray)
set_target_properties(_core PROPERTIES INSTALL_RPATH "${_rpath}")
install(TARGETS _core LIBRARY DESTINATION fluidray COMPONENT fluidray_python)
