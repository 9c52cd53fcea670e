# Installs headers, libraries and a CMake package so that find_package(fluidray) works.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/fluidray DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        PATTERN "*.in" EXCLUDE)
if(EXISTS ${PROJECT_BINARY_DIR}/include/fluidray)
  install(DIRECTORY ${PROJECT_BINARY_DIR}/include/fluidray DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endif()

set(_fluidray_targets fluidray_core fluidray_preprocess fluidray_render fluidray_io fluidray_cxx)
foreach(t fluidray fluidray_stub fluidray_parallel fluidray_insitu fluidray_fortran)
  if(TARGET ${t})
    list(APPEND _fluidray_targets ${t})
  endif()
endforeach()
install(TARGETS ${_fluidray_targets} EXPORT fluidrayTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT fluidrayTargets NAMESPACE fluidray:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/fluidray)

configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/fluidrayConfig.cmake.in
  ${PROJECT_BINARY_DIR}/fluidrayConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/fluidray)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/fluidrayConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/fluidrayConfig.cmake ${PROJECT_BINARY_DIR}/fluidrayConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/fluidray)
