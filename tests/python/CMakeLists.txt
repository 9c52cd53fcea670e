# pytest tests of the Python binding (python/, docs/PYTHON.md), one ctest per file, run with the
# .venv interpreter into which scripts/setup installs the package built against this build's
# libfluidray. Only in an uninstrumented build with the apps: the package is not a sanitizer
# build (a plain interpreter cannot load one), and the round trips call this build's CLI.
set(_python ${PROJECT_SOURCE_DIR}/.venv/bin/python)
if(FLUIDRAY_SANITIZE OR FLUIDRAY_FUZZ OR FLUIDRAY_TSAN OR NOT FLUIDRAY_BUILD_APPS)
  return()
endif()
if(NOT EXISTS ${_python})
  message(STATUS "tests/python: ${_python} is missing (scripts/setup makes it); no python tests")
  return()
endif()
file(GLOB _files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
foreach(file ${_files})
  get_filename_component(name ${file} NAME_WE)
  string(REGEX REPLACE "^test_" "" name ${name})
  add_test(NAME python.${name}
    COMMAND ${_python} -m pytest -q -p no:cacheprovider ${file}
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(python.${name} PROPERTIES LABELS python TIMEOUT 300
    ENVIRONMENT "FLUIDRAY_RENDER=$<TARGET_FILE:fluidray-render>;OMP_NUM_THREADS=2")
endforeach()
