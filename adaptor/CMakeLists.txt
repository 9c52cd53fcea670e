# libfluidray: the C ABI (shared, only fluidray_* exported) and a stub backend with the same ABI.
if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fluidray.cpp)
  return()
endif()
configure_file(${PROJECT_SOURCE_DIR}/include/fluidray/fluidray_version.h.in
               ${PROJECT_BINARY_DIR}/include/fluidray/fluidray_version.h @ONLY)

file(GLOB _adaptor_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER _adaptor_srcs EXCLUDE REGEX "stub\\.cpp$")
add_library(fluidray SHARED ${_adaptor_srcs})
add_library(fluidray::fluidray ALIAS fluidray)
target_include_directories(fluidray PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(fluidray PRIVATE fluidray_cxx MPI::MPI_C)
set_target_properties(fluidray PROPERTIES
  C_VISIBILITY_PRESET hidden CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
  VERSION ${PROJECT_VERSION} SOVERSION ${FLUIDRAY_ABI_VERSION})
target_link_options(fluidray PRIVATE
  -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/export.map -Wl,--exclude-libs,ALL)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/stub.cpp)
  add_library(fluidray_stub SHARED stub.cpp)
  target_include_directories(fluidray_stub PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
    $<INSTALL_INTERFACE:include>)
  set_target_properties(fluidray_stub PROPERTIES
    C_VISIBILITY_PRESET hidden CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
    VERSION ${PROJECT_VERSION} SOVERSION ${FLUIDRAY_ABI_VERSION})
  target_link_options(fluidray_stub PRIVATE -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/export.map)
endif()
