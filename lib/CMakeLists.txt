# The core library, one static library per stage of the data flow; fluidray_cxx joins them.
set(FLUIDRAY_INCLUDE ${PROJECT_SOURCE_DIR}/include)

function(fluidray_stage name dir)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
  add_library(${name} STATIC ${srcs})
  target_include_directories(${name}
    PUBLIC $<BUILD_INTERFACE:${FLUIDRAY_INCLUDE}> $<INSTALL_INTERFACE:include>
    PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_features(${name} PUBLIC cxx_std_17)
endfunction()

fluidray_stage(fluidray_core core)
target_link_libraries(fluidray_core PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX)

fluidray_stage(fluidray_preprocess preprocess)
target_link_libraries(fluidray_preprocess PUBLIC fluidray_core PRIVATE libcuckoo::libcuckoo)

fluidray_stage(fluidray_render render)
target_link_libraries(fluidray_render PUBLIC fluidray_core PRIVATE embree)

fluidray_stage(fluidray_io io)
target_link_libraries(fluidray_io PUBLIC fluidray_core PRIVATE PkgConfig::OIIO)

file(GLOB _parallel_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/parallel/*.cpp)
if(_parallel_srcs)
  fluidray_stage(fluidray_parallel parallel)
  target_link_libraries(fluidray_parallel PUBLIC fluidray_preprocess fluidray_render MPI::MPI_CXX
                        PRIVATE libcuckoo::libcuckoo)
endif()

# The in-situ engine (validate, distribute, preprocess, render, publish) and the one stats writer.
if(TARGET fluidray_parallel)
  fluidray_stage(fluidray_insitu insitu)
  target_link_libraries(fluidray_insitu PUBLIC fluidray_parallel fluidray_io
                        PRIVATE nlohmann_json::nlohmann_json)
endif()

# Everything a C++ program (apps, tests, benchmarks) links.
add_library(fluidray_cxx INTERFACE)
target_link_libraries(fluidray_cxx INTERFACE fluidray_core fluidray_preprocess fluidray_render fluidray_io)
if(TARGET fluidray_parallel)
  target_link_libraries(fluidray_cxx INTERFACE fluidray_parallel fluidray_insitu)
endif()
