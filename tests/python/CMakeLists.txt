# pytest tests of the Python binding (python/, docs/PYTHON.md), one ctest per file, run with the
# .venv interpreter into which scripts/setup installs the package built against this build's
# libfluidray. Only in an uninstrumented build with the apps: the package is not a sanitizer
# build (a plain interpreter cannot load one), and the round trips call this build's CLI.
set(_python ${PROJECT_SOURCE_DIR}/.venv/bin/python)
if(FLUIDRAY_SANITIZE OR FLUIDRAY_FUZZ OR FLUIDRAY_TSAN OR NOT FLUIDRAY_BUILD_APPS)
  return()
endif()
# Without the interpreter one test stands in for the files and reports itself skipped (exit 77;
# a failure under CI, where scripts/setup has made .venv), so a missing .venv is never a pass.
if(NOT EXISTS ${_python})
  message(STATUS "tests/python: ${_python} is missing (scripts/setup makes it); python.venv skips")
  add_test(NAME python.venv COMMAND sh -c "echo \"skipped: $0 is missing (scripts/setup makes it)\"
[ -z \"\${CI+set}\" ] || { echo 'CI is set: a missing .venv is a failure'; exit 1; }
exit 77" ${_python})
  set_tests_properties(python.venv PROPERTIES LABELS python SKIP_RETURN_CODE 77)
  return()
endif()
file(GLOB _files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
foreach(file ${_files})
  get_filename_component(name ${file} NAME_WE)
  string(REGEX REPLACE "^test_" "" name ${name})
  add_test(NAME python.${name}
    COMMAND ${_python} ${PROJECT_SOURCE_DIR}/cmake/run_pytest.py -q -p no:cacheprovider ${file}
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  # run_pytest.py: exit 77 when a test skipped (pysplishsplash or libGL missing), 1 under CI.
  set_tests_properties(python.${name} PROPERTIES LABELS python TIMEOUT 300 SKIP_RETURN_CODE 77
    ENVIRONMENT "FLUIDRAY_RENDER=$<TARGET_FILE:fluidray-render>;OMP_NUM_THREADS=2")
endforeach()

# The same package under numpy 2 (python.numpy2): .venv-numpy2, which scripts/setup makes with
# numpy 2 and pytest from PyPI and no system site packages, runs the tests that need no more
# (matplotlib, pysplishsplash are not there). Registered whether or not it exists yet (setup
# makes it after configuring); missing, the test fails under CI and is skipped elsewhere.
set(_numpy2_tests test_numpy_abi.py test_arrays.py test_roundtrip.py test_insitu.py
    test_threads_memory.py)
add_test(NAME python.numpy2
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/run_numpy2.py
          ${PROJECT_SOURCE_DIR}/.venv-numpy2/bin/python ${_numpy2_tests}
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(python.numpy2 PROPERTIES LABELS python TIMEOUT 300 SKIP_RETURN_CODE 77
  ENVIRONMENT "FLUIDRAY_RENDER=$<TARGET_FILE:fluidray-render>;OMP_NUM_THREADS=2")
