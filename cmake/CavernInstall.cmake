# Installs the cavern command, the built plugins and the SDK with a CMake package config so a
# plugin can be built out of tree: find_package(cavern) then cavern_add_plugin(...).
include(CMakePackageConfigHelpers)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/engine/include/cavern DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS cavern_sdk EXPORT cavernTargets)
install(EXPORT cavernTargets NAMESPACE cavern:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cavern)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/cavernConfig.cmake.in
  ${CMAKE_BINARY_DIR}/cavernConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cavern
  PATH_VARS CAVERN_INSTALL_PLUGIN_DIR)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/cavernConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_BINARY_DIR}/cavernConfig.cmake ${CMAKE_BINARY_DIR}/cavernConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cavern)
