# Distributed preprocessing under mpirun: per-rank models with halos against the single-rank one.
add_executable(test_distributed_preprocess test_distributed_preprocess.cpp)
target_link_libraries(test_distributed_preprocess PRIVATE fluidray_cxx MPI::MPI_CXX)
target_include_directories(test_distributed_preprocess PRIVATE ${PROJECT_SOURCE_DIR}/lib)
set_target_properties(test_distributed_preprocess PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
foreach(np 2 3)
  foreach(split slabs scatter onerank)
    add_test(NAME parallel.preprocess.np${np}.${split}
             COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_FLAGS} -np ${np}
                     $<TARGET_FILE:test_distributed_preprocess> --split ${split})
    set_tests_properties(parallel.preprocess.np${np}.${split} PROPERTIES
      LABELS "parallel;mpi" TIMEOUT 300 ENVIRONMENT "OMP_NUM_THREADS=1")
  endforeach()
endforeach()
