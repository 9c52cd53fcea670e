# libfluidray: the C ABI (shared, only fluidray_* exported) and a stub backend with the same ABI.
if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fluidray.cpp)
  return()
endif()
configure_file(${PROJECT_SOURCE_DIR}/include/fluidray/fluidray_version.h.in
               ${PROJECT_BINARY_DIR}/include/fluidray/fluidray_version.h @ONLY)

# Entry points, argument checks and settings, shared by both libraries.
set(_abi_common fluidray.cpp settings.cpp views.cpp)

function(fluidray_abi_library name)
  target_include_directories(${name}
    PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
           $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
           $<INSTALL_INTERFACE:include>
    PRIVATE ${PROJECT_SOURCE_DIR}/lib ${CMAKE_CURRENT_SOURCE_DIR})
  set_target_properties(${name} PROPERTIES
    C_VISIBILITY_PRESET hidden CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
    VERSION ${PROJECT_VERSION} SOVERSION ${FLUIDRAY_ABI_VERSION}
    LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/export.map)
  # Static stage libraries and their dependencies stay inside; only fluidray_* is exported.
  target_link_options(${name} PRIVATE
    -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/export.map -Wl,--exclude-libs,ALL)
  if(NOT FLUIDRAY_SANITIZER_IN_EXE) # clang's sanitizer runtimes are in the executable
    target_link_options(${name} PRIVATE -Wl,--no-undefined)
  endif()
endfunction()

# The in-situ backend calls the engine (lib/insitu), which needs the parallel stage, and runs
# the frame server (server/) on rank 0 when asked to.
if(TARGET fluidray_insitu)
  add_library(fluidray SHARED ${_abi_common} insitu.cpp)
  add_library(fluidray::fluidray ALIAS fluidray)
  fluidray_abi_library(fluidray)
  target_link_libraries(fluidray PRIVATE fluidray_cxx fluidray_server MPI::MPI_C)
endif()

# Checks and records calls only: links neither Embree nor ZeroMQ.
add_library(fluidray_stub SHARED ${_abi_common} stub.cpp)
fluidray_abi_library(fluidray_stub)
target_link_libraries(fluidray_stub PRIVATE fluidray_core MPI::MPI_C)
