# Thin clients: build/bin/fluidray-client (C++); client/python/fluidray_client is the Python one.
if(NOT TARGET fluidray_server)
  return()
endif()
add_executable(fluidray-client main.cpp client.cpp)
target_link_libraries(fluidray-client PRIVATE fluidray_server CLI11::CLI11)
install(TARGETS fluidray-client RUNTIME DESTINATION bin)
