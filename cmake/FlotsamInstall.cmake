# Installs the libraries and a package config, so that a game project can call
# find_package(Flotsam) and link flotsam::fluid / flotsam::coupling, and
# flotsam::scene to load scene files into its own world.
# tests/install/ checks it from a temporary install.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(flotsam_installed flotsam_fluid flotsam_coupling)
set(flotsam_headers src/include/flotsam coupling/include/flotsam)
if(TARGET flotsam_scene)
  list(APPEND flotsam_installed flotsam_scene flotsam_surface)
  list(APPEND flotsam_headers cli/include/flotsam)
endif()
install(TARGETS ${flotsam_installed} EXPORT FlotsamTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${flotsam_headers} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT FlotsamTargets NAMESPACE flotsam:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/Flotsam)
configure_package_config_file(cmake/FlotsamConfig.cmake.in
                              "${PROJECT_BINARY_DIR}/FlotsamConfig.cmake"
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/Flotsam)
write_basic_package_version_file("${PROJECT_BINARY_DIR}/FlotsamConfigVersion.cmake"
                                 COMPATIBILITY SameMinorVersion)
install(FILES "${PROJECT_BINARY_DIR}/FlotsamConfig.cmake"
              "${PROJECT_BINARY_DIR}/FlotsamConfigVersion.cmake"
              cmake/FindFlotsamBullet.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/Flotsam)
if(FLOTSAM_BUILD_CLI)
  install(TARGETS flotsam RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
