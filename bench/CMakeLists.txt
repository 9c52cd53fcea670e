# Benchmarks: each bench/<name>.cpp is a program bench_<name> that prints JSON.
file(GLOB _benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${_benches})
  get_filename_component(name ${src} NAME_WE)
  add_executable(bench_${name} ${src})
  target_include_directories(bench_${name} PRIVATE ${PROJECT_SOURCE_DIR}/lib ${PROJECT_SOURCE_DIR}/bench)
  target_link_libraries(bench_${name} PRIVATE fluidray_cxx nlohmann_json::nlohmann_json CLI11::CLI11)
endforeach()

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
