# Unit tests: one Catch2 executable per stage, from tests/unit/test_<stage>_*.cpp.
add_library(fluidray_catch_main OBJECT catch_main.cpp)
target_link_libraries(fluidray_catch_main PRIVATE Catch2::Catch2)

function(fluidray_unit name pattern)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${pattern})
  if(NOT srcs)
    return()
  endif()
  add_executable(${name} ${srcs} $<TARGET_OBJECTS:fluidray_catch_main>)
  target_link_libraries(${name} PRIVATE Catch2::Catch2 ${ARGN})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/lib ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    FLUIDRAY_TEST_DATA="${FLUIDRAY_TEST_DATA}" FLUIDRAY_SHARED_DATA="${FLUIDRAY_SHARED_DATA}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  # Exit 77: a case skipped (FLUIDRAY_SKIP in skip.hpp, a missing input), reported as skipped.
  catch_discover_tests(${name} TEST_PREFIX "${name}: "
                       PROPERTIES LABELS unit TIMEOUT 300 SKIP_RETURN_CODE 77)
endfunction()

fluidray_unit(unit_core "test_core_*.cpp" fluidray_core)
fluidray_unit(unit_preprocess "test_preprocess_*.cpp" fluidray_preprocess fluidray_io libcuckoo::libcuckoo)
fluidray_unit(unit_io "test_io_*.cpp" fluidray_io)
fluidray_unit(unit_render "test_render_*.cpp" fluidray_render fluidray_preprocess fluidray_io embree)
# FLUIDRAY_UPDATE_GOLDEN=1 under CI must fail with its message (exit status of failed checks,
# not a signal) and write nothing, here into a scratch folder instead of tests/data/golden.
if(TARGET unit_render)
  set(scratch ${CMAKE_CURRENT_BINARY_DIR}/golden_refusal)
  add_test(NAME unit_render.golden_update_refused_under_ci
           COMMAND sh -c "rm -rf \"$1\" && mkdir -p \"$1\" || exit 1
out=$(CI=true FLUIDRAY_UPDATE_GOLDEN=1 FLUIDRAY_GOLDEN_DIR=\"$1\" \"$0\" '[golden]' 2>&1)
rc=$?
echo \"exit status $rc\"; echo \"$out\" | grep -m1 refused
[ $rc -ne 0 ] && [ $rc -lt 128 ] || exit 1
echo \"$out\" | grep -q 'FLUIDRAY_UPDATE_GOLDEN=1 is refused because CI is set' || exit 1
[ -z \"$(ls -A \"$1\")\" ] || { echo 'golden files were written'; exit 1; }"
                   $<TARGET_FILE:unit_render> ${scratch})
  set_tests_properties(unit_render.golden_update_refused_under_ci PROPERTIES LABELS unit TIMEOUT 300)
endif()
if(TARGET fluidray_parallel)
  fluidray_unit(unit_parallel "test_parallel_*.cpp" fluidray_parallel)
  fluidray_unit(unit_insitu "test_insitu_*.cpp" fluidray_insitu nlohmann_json::nlohmann_json)
endif()
