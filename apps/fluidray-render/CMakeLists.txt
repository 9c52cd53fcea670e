# fluidray-render: offline rendering of particle files, and `fluidray-render compare` for
# depth-image error against a reference (SPEC "Offline command line").
add_executable(fluidray-render main.cpp options.cpp run.cpp outputs.cpp compare.cpp)
target_link_libraries(fluidray-render PRIVATE fluidray_cxx nlohmann_json::nlohmann_json CLI11::CLI11)
install(TARGETS fluidray-render RUNTIME DESTINATION bin)
