# Distributed preprocessing under mpirun: per-rank models with halos against the single-rank one.
add_executable(test_distributed_preprocess test_distributed_preprocess.cpp)
target_link_libraries(test_distributed_preprocess PRIVATE fluidray_cxx MPI::MPI_CXX)
target_include_directories(test_distributed_preprocess PRIVATE ${PROJECT_SOURCE_DIR}/lib)
set_target_properties(test_distributed_preprocess PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)

# parallel_preprocess_test(<name> <args>...): the program at 2 and 3 ranks.
function(parallel_preprocess_test name)
  foreach(np 2 3)
    add_test(NAME parallel.preprocess.np${np}.${name}
             COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_FLAGS} -np ${np}
                     $<TARGET_FILE:test_distributed_preprocess> ${ARGN})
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
