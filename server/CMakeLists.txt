# The frame server (server/): a static library libfluidray links; headers are included
# as "server/<name>.hpp".
pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)
add_library(fluidray_server STATIC encode.cpp view.cpp protocol.cpp curve.cpp frame_server.cpp
  engine_link.cpp)
target_include_directories(fluidray_server PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_compile_features(fluidray_server PUBLIC cxx_std_17)
find_package(Threads REQUIRED)
target_link_libraries(fluidray_server
  PUBLIC fluidray_render fluidray_io cppzmq nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE PkgConfig::TURBOJPEG PkgConfig::OIIO)
