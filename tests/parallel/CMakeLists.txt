# Distributed preprocessing under mpirun: per-rank models with halos against the single-rank one.
add_executable(test_distributed_preprocess test_distributed_preprocess.cpp)
target_link_libraries(test_distributed_preprocess PRIVATE fluidray_cxx MPI::MPI_CXX)
target_include_directories(test_distributed_preprocess PRIVATE ${PROJECT_SOURCE_DIR}/lib)
set_target_properties(test_distributed_preprocess PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)

# parallel_preprocess_test(<name> <args>...): the program at 2 and 3 ranks (NP_ONE: at 1 too).
function(parallel_preprocess_test name)
  cmake_parse_arguments(T "NP_ONE" "" "" ${ARGN})
  set(_nps 2 3)
  if(T_NP_ONE)
    set(_nps 1 2 3)
  endif()
  foreach(np ${_nps})
    add_test(NAME parallel.preprocess.np${np}.${name}
             COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_FLAGS} -np ${np}
                     $<TARGET_FILE:test_distributed_preprocess> ${T_UNPARSED_ARGUMENTS})
    set_tests_properties(parallel.preprocess.np${np}.${name} PROPERTIES
      LABELS "parallel;mpi" TIMEOUT 300 ENVIRONMENT "OMP_NUM_THREADS=1")
  endforeach()
endfunction()

# fluidray's own halo.
foreach(split slabs scatter onerank)
  parallel_preprocess_test(${split} --split ${split})
endforeach()
# The solver's ghosts: as wide as needed (3 h_max), thin (2 h_max) with the shell topped up, of
# unknown width, with periodic images, with full and half neighbour lists; bad ghosts.
parallel_preprocess_test(ghosts.wide --ghosts wide)
parallel_preprocess_test(ghosts.wide.full --ghosts wide --lists full)
parallel_preprocess_test(ghosts.wide.half --ghosts wide --lists half)
parallel_preprocess_test(ghosts.thin --ghosts thin)
parallel_preprocess_test(ghosts.thin.full --ghosts thin --lists full)
parallel_preprocess_test(ghosts.unknown.full --ghosts unknown --lists full)
parallel_preprocess_test(ghosts.periodic.full --ghosts wide --lists full --periodic)
parallel_preprocess_test(ghosts.scatter --split scatter --ghosts wide)
parallel_preprocess_test(ghosts.bad.owner_index --ghosts wide --bad owner-index)
parallel_preprocess_test(ghosts.bad.stale --ghosts wide --bad stale)
# Periodic images not marked and no owners (issue 19): one rank leaves every ghost out, as
# several ranks do (their own halo), so 1, 2 and 3 ranks give the image without images.
parallel_preprocess_test(ghosts.periodic.unmarked.full --ghosts wide --lists full --periodic
                         --unmarked NP_ONE)
# Ghosts by global id (particle_id): the owners resolved in the halo exchange, then as above.
parallel_preprocess_test(ids.wide --ghosts wide --ids NP_ONE)
parallel_preprocess_test(ids.wide.half --ghosts wide --ids --lists half NP_ONE)
parallel_preprocess_test(ids.thin --ghosts thin --ids NP_ONE)
parallel_preprocess_test(ids.periodic.full --ghosts wide --ids --lists full --periodic NP_ONE)
parallel_preprocess_test(ids.scatter --split scatter --ghosts wide --ids)
foreach(bad unknown-id twice-id repeated-id stale)
  parallel_preprocess_test(ids.bad.${bad} --ghosts wide --ids --bad ${bad})
endforeach()

# Small frames through the in-situ engine: Auto preprocesses them at rank 0.
add_executable(test_small_frames test_small_frames.cpp)
target_link_libraries(test_small_frames PRIVATE fluidray_cxx MPI::MPI_CXX nlohmann_json::nlohmann_json)
target_include_directories(test_small_frames PRIVATE ${PROJECT_SOURCE_DIR}/lib)
set_target_properties(test_small_frames PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
foreach(np 2 3)
  add_test(NAME parallel.small_frames.np${np}
           COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_FLAGS} -np ${np} $<TARGET_FILE:test_small_frames>)
  set_tests_properties(parallel.small_frames.np${np} PROPERTIES
    LABELS "parallel;mpi" TIMEOUT 300 ENVIRONMENT "OMP_NUM_THREADS=1")
endforeach()

# Sort-last compositing (lib/parallel/composite.*): nearest depth and "over" against the serial
# per-pixel reduction, at 2, 3, 4 and 8 ranks (oversubscribed).
add_executable(test_composite test_composite.cpp)
target_link_libraries(test_composite PRIVATE fluidray_cxx MPI::MPI_CXX)
target_include_directories(test_composite PRIVATE ${PROJECT_SOURCE_DIR}/lib)
set_target_properties(test_composite PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
foreach(np 2 3 4 8)
  add_test(NAME parallel.composite.np${np}
           COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_FLAGS} -np ${np} $<TARGET_FILE:test_composite>)
  set_tests_properties(parallel.composite.np${np} PROPERTIES
    LABELS "parallel;mpi" TIMEOUT 300 ENVIRONMENT "OMP_NUM_THREADS=1")
endforeach()
