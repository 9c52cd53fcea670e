# libFuzzer targets (FLUIDRAY_FUZZ=ON, clang): one per file reader and one for the C ABI's
# frame checks. Label fuzz: each target replays its seeds and regressions, then fuzzes for a
# fixed number of runs from a fixed seed. scripts/fuzz runs them for longer.
if(NOT FLUIDRAY_FUZZ)
  return()
endif()

set(_corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
set(_regressions ${CMAKE_CURRENT_SOURCE_DIR}/regressions)
add_custom_target(fuzz)

function(fluidray_fuzz_target target runs)
  add_dependencies(fuzz fuzz_${target})
  set_target_properties(fuzz_${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  # New inputs go to the build tree; the seeds in the source tree are only read.
  set(_work ${CMAKE_CURRENT_BINARY_DIR}/work/${target})
  set(_replay ${_corpus}/${target})
  if(EXISTS ${_regressions}/${target})
    list(APPEND _replay ${_regressions}/${target})
  endif()
  add_test(NAME fuzz.${target}.replay COMMAND fuzz_${target} -runs=0 ${_replay})
  add_test(NAME fuzz.${target}.clean COMMAND sh -c "rm -rf '${_work}' && mkdir -p '${_work}'")
  add_test(NAME fuzz.${target}.run
    COMMAND fuzz_${target} -seed=1 -runs=${runs} -max_len=4096 -timeout=10 -rss_limit_mb=2048
            -print_final_stats=1 -artifact_prefix=${_work}/ ${_work} ${_corpus}/${target})
  set_tests_properties(fuzz.${target}.clean PROPERTIES FIXTURES_SETUP fuzz_${target}_work)
  set_tests_properties(fuzz.${target}.run PROPERTIES FIXTURES_REQUIRED fuzz_${target}_work)
  set_tests_properties(fuzz.${target}.clean fuzz.${target}.replay fuzz.${target}.run
                       PROPERTIES LABELS fuzz TIMEOUT 300)
endfunction()

foreach(format vtk ply csv obj)
  add_executable(fuzz_${format} reader.cpp)
  target_compile_definitions(fuzz_${format} PRIVATE FLUIDRAY_FUZZ_FORMAT=${format})
  target_include_directories(fuzz_${format} PRIVATE ${PROJECT_SOURCE_DIR}/lib)
  target_link_libraries(fuzz_${format} PRIVATE fluidray_io)
  fluidray_fuzz_target(${format} 100000)
endforeach()

if(TARGET fluidray)
  add_executable(fuzz_frame frame.cpp)
  target_link_libraries(fuzz_frame PRIVATE fluidray)
  fluidray_fuzz_target(frame 20000)
endif()
