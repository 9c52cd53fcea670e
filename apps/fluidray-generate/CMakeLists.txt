# fluidray-generate: writes a synthetic dam-break frame (or a lattice block) as binary legacy VTK.
add_executable(fluidray-generate main.cpp vtk_writer.cpp)
target_link_libraries(fluidray-generate PRIVATE fluidray_cxx CLI11::CLI11)
