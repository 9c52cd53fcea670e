# Benchmarks: each bench/<name>.cpp is a program bench_<name> that prints JSON.
file(GLOB _benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${_benches})
  get_filename_component(name ${src} NAME_WE)
  add_executable(bench_${name} ${src})
  target_include_directories(bench_${name} PRIVATE ${PROJECT_SOURCE_DIR}/lib ${PROJECT_SOURCE_DIR}/bench)
  target_link_libraries(bench_${name} PRIVATE fluidray_cxx nlohmann_json::nlohmann_json CLI11::CLI11)
endforeach()
