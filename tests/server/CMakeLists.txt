# Server tests (label server): the frame server against a fake renderer on loopback, and both
# clients against a fake server process.
if(NOT TARGET fluidray_server)
  return()
endif()
file(GLOB _server_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(server_tests ${_server_tests} catch_main.cpp)
target_link_libraries(server_tests PRIVATE fluidray_server Catch2::Catch2)
target_include_directories(server_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(server_tests PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
catch_discover_tests(server_tests TEST_PREFIX "server: " PROPERTIES LABELS server TIMEOUT 120)

# The clients against a fake server process (tests/server/test_clients.py, pytest).
add_executable(fake_server fake_server.cpp)
target_link_libraries(fake_server PRIVATE fluidray_server)
target_include_directories(fake_server PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(fake_server PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
if(TARGET fluidray-client)
  add_test(NAME server.clients
    COMMAND ${PROJECT_SOURCE_DIR}/.venv/bin/python -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/test_clients.py)
  set_tests_properties(server.clients PROPERTIES LABELS server TIMEOUT 900
    ENVIRONMENT "FLUIDRAY_FAKE_SERVER=$<TARGET_FILE:fake_server>;FLUIDRAY_CLIENT=$<TARGET_FILE:fluidray-client>")
endif()

# The seam with the real in-situ engine (EngineLink, no MPI).
if(TARGET fluidray_insitu)
  add_executable(server_engine_tests engine_link_test.cpp catch_main.cpp)
  target_link_libraries(server_engine_tests PRIVATE fluidray_server fluidray_cxx Catch2::Catch2)
  target_include_directories(server_engine_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  set_target_properties(server_engine_tests PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  catch_discover_tests(server_engine_tests TEST_PREFIX "server: " PROPERTIES LABELS server TIMEOUT 120)
endif()
