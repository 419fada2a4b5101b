# The SDK: public headers plugins include (plain C ABI + header-only C++ helpers).
add_library(cavern_sdk INTERFACE)
add_library(cavern::sdk ALIAS cavern_sdk)
target_include_directories(cavern_sdk INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(cavern_sdk INTERFACE nlohmann_json::nlohmann_json Boost::headers)
target_compile_features(cavern_sdk INTERFACE cxx_std_20)
set_target_properties(cavern_sdk PROPERTIES EXPORT_NAME sdk)

# The engine library: each area folder under src/ adds its sources with target_sources.
add_library(cavern_engine STATIC)
target_include_directories(cavern_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(cavern_engine PUBLIC cavern_sdk Eigen3::Eigen Threads::Threads
                      ${CMAKE_DL_LIBS} PRIVATE cavern_warnings)
target_compile_definitions(cavern_engine PUBLIC
  CAVERN_VERSION="${PROJECT_VERSION}"
  CAVERN_BUILD_PLUGIN_DIR="${CAVERN_PLUGIN_DIR}"
  CAVERN_INSTALL_PLUGIN_DIR="${CMAKE_INSTALL_PREFIX}/${CAVERN_INSTALL_PLUGIN_DIR}")
cavern_add_subdirs(${CMAKE_CURRENT_SOURCE_DIR}/src/*/CMakeLists.txt)

