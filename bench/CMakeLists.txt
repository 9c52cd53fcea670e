# Benchmarks: each bench/<name>.cpp is a program bench_<name> that prints JSON.
file(GLOB _benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# bench_peers meshes fluidray's field with OpenVDB (libopenvdb-dev); without it bench_peers is
# left out. Found by hand: Debian's FindOpenVDB.cmake needs Boost's iostreams CMake config, which
# is not installed, and its REQUIRED find fails the configure even when called QUIET.
find_path(FLUIDRAY_OPENVDB_INCLUDE openvdb/openvdb.h)
find_library(FLUIDRAY_OPENVDB_LIBRARY openvdb)
find_library(FLUIDRAY_IMATH_LIBRARY NAMES Imath-3_1 Imath) # openvdb's half type
find_package(TBB QUIET CONFIG)
if(NOT (FLUIDRAY_OPENVDB_INCLUDE AND FLUIDRAY_OPENVDB_LIBRARY AND FLUIDRAY_IMATH_LIBRARY AND
        TARGET TBB::tbb))
  message(STATUS "OpenVDB not found: bench_peers is not built")
  list(FILTER _benches EXCLUDE REGEX "/peers\\.cpp$")
endif()
foreach(src ${_benches})
  get_filename_component(name ${src} NAME_WE)
  add_executable(bench_${name} ${src})
  target_include_directories(bench_${name} PRIVATE ${PROJECT_SOURCE_DIR}/lib ${PROJECT_SOURCE_DIR}/bench)
  target_link_libraries(bench_${name} PRIVATE fluidray_cxx nlohmann_json::nlohmann_json CLI11::CLI11)
endforeach()

if(TARGET bench_peers)
  target_include_directories(bench_peers SYSTEM PRIVATE ${FLUIDRAY_OPENVDB_INCLUDE})
  target_link_libraries(bench_peers PRIVATE ${FLUIDRAY_OPENVDB_LIBRARY} ${FLUIDRAY_IMATH_LIBRARY}
                                            TBB::tbb)
  if(FLUIDRAY_BUILD_TESTS)
    # The MC sampler against field_brute_force, the band against dense sampling, and the MC
    # image's error falling with the spacing, on a 20 000-particle frame at 64x36.
    add_test(NAME bench.peers.self_test
           COMMAND bench_peers --self-test --sizes 64x36 --spacings 1 0.5 0.25)
    set_tests_properties(bench.peers.self_test PROPERTIES LABELS bench TIMEOUT 60)
  endif()
endif()

# docs/BENCHMARKS.md is generated from bench/results/*.json by bench/report.py; this test
# regenerates it and fails (with a diff) when the committed file differs.
if(FLUIDRAY_BUILD_TESTS)
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  add_test(NAME docs.benchmarks
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/report.py --check
                   --out ${PROJECT_SOURCE_DIR}/docs/BENCHMARKS.md)
  set_tests_properties(docs.benchmarks PROPERTIES LABELS docs TIMEOUT 60)
endif()

# The frame server's benchmarks (bench_server_*) link fluidray_server.
if(TARGET fluidray_server)
  foreach(b bench_server_encode bench_server_latency bench_live_reduced)
    if(TARGET ${b})
      target_link_libraries(${b} PRIVATE fluidray_server)
    endif()
  endforeach()
endif()

# bench_peers_vdb, the OpenVDB particles-to-level-set mesh producer (bench/peers/make_meshes.py),
# links OpenVDB as bench_peers does; without it, it is left out. The finds are bench_peers' above
# (cached, so no-ops after it), repeated so that this block stands alone.
if(TARGET bench_peers_vdb)
  find_path(FLUIDRAY_OPENVDB_INCLUDE openvdb/openvdb.h)
  find_library(FLUIDRAY_OPENVDB_LIBRARY openvdb)
  find_library(FLUIDRAY_IMATH_LIBRARY NAMES Imath-3_1 Imath)
  find_package(TBB QUIET CONFIG)
  set(_vdb_found FALSE)
  if(FLUIDRAY_OPENVDB_INCLUDE AND FLUIDRAY_OPENVDB_LIBRARY AND FLUIDRAY_IMATH_LIBRARY AND
     TARGET TBB::tbb)
    set(_vdb_found TRUE)
    target_include_directories(bench_peers_vdb SYSTEM PRIVATE ${FLUIDRAY_OPENVDB_INCLUDE})
    target_link_libraries(bench_peers_vdb PRIVATE ${FLUIDRAY_OPENVDB_LIBRARY}
                                                  ${FLUIDRAY_IMATH_LIBRARY} TBB::tbb)
  else()
    message(STATUS "OpenVDB not found: bench_peers_vdb left out")
    set_target_properties(bench_peers_vdb PROPERTIES EXCLUDE_FROM_ALL TRUE)
  endif()
  # The mesh producers on tiny frames: closed meshes at the expected radius and extent.
  # splashsurf runs in scripts/setup's .venv; without it the test reports itself skipped.
  if(FLUIDRAY_BUILD_TESTS)
    set(FLUIDRAY_VENV_PYTHON ${PROJECT_SOURCE_DIR}/.venv/bin/python CACHE FILEPATH
        "Python with pysplashsurf (scripts/setup's .venv)")
    if(_vdb_found)
      add_test(NAME bench.peers_vdb
               COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/peers/test_producers.py
                       vdb --exe $<TARGET_FILE:bench_peers_vdb>)
      set_tests_properties(bench.peers_vdb PROPERTIES LABELS bench TIMEOUT 60)
    endif()
    add_test(NAME bench.peers_splashsurf
             COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/peers/test_producers.py
                     splashsurf --python ${FLUIDRAY_VENV_PYTHON})
    set_tests_properties(bench.peers_splashsurf PROPERTIES LABELS bench TIMEOUT 60
                         SKIP_RETURN_CODE 77)
  endif()
endif()
