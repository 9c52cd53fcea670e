# Installs the build into a scratch prefix and builds a consumer with find_package(fluidray).
# A sanitized build installs sanitized static libraries: the consumer must link the runtimes.
set(_consumer_flags "")
if(FLUIDRAY_SANITIZE)
  set(_consumer_flags "-fsanitize=address,undefined")
endif()
add_test(NAME install.find_package
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${PROJECT_BINARY_DIR} "-DSANITIZE_FLAGS=${_consumer_flags}"
    -DCONSUMER_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work
    -P ${CMAKE_CURRENT_SOURCE_DIR}/install_test.cmake)
set_tests_properties(install.find_package PROPERTIES LABELS install TIMEOUT 600 RUN_SERIAL TRUE)
