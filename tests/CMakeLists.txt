find_package(GTest REQUIRED)
find_package(benchmark CONFIG QUIET)
include(GoogleTest)

# cavern_add_test(NAME <name> SOURCES ... [INTERVAL_SOURCES ...] [LIBRARIES ...] [LABELS ...])
# A GoogleTest executable whose tests see the build's plugin folder, the source tree and the
# cavern command through the environment (CAVERN_TEST_PLUGIN_DIR, CAVERN_SOURCE_DIR, CAVERN_BIN).
function(cavern_add_test)
  cmake_parse_arguments(T "" "NAME" "SOURCES;INTERVAL_SOURCES;LIBRARIES;LABELS" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES} ${T_INTERVAL_SOURCES})
  if(T_INTERVAL_SOURCES)
    cavern_interval_sources(${T_INTERVAL_SOURCES})
  endif()
  target_link_libraries(${T_NAME} PRIVATE cavern_engine cavern_warnings GTest::gtest_main GTest::gmock
                        ${T_LIBRARIES})
  target_include_directories(${T_NAME} PRIVATE ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/plugins)
  target_compile_definitions(${T_NAME} PRIVATE
    CAVERN_SOURCE_DIR="${PROJECT_SOURCE_DIR}" CAVERN_TEST_PLUGIN_DIR="${CAVERN_PLUGIN_DIR}"
    CAVERN_FIXTURE_DIR="${CMAKE_BINARY_DIR}/tests/fixtures" CAVERN_BIN="$<TARGET_FILE:cavern>")
  add_dependencies(${T_NAME} cavern cavern_all_plugins)
  set(_props ENVIRONMENT "CAVERN_PLUGIN_PATH=")
  if(T_LABELS)
    list(APPEND _props LABELS "${T_LABELS}")
  endif()
  gtest_discover_tests(${T_NAME} DISCOVERY_TIMEOUT 60 PROPERTIES ${_props})
endfunction()

# All plugins as one target so tests can depend on them.
add_custom_target(cavern_all_plugins)
get_property(_plugins GLOBAL PROPERTY CAVERN_PLUGINS)
if(_plugins)
  add_dependencies(cavern_all_plugins ${_plugins})
endif()

cavern_add_subdirs(${CMAKE_CURRENT_SOURCE_DIR}/*/CMakeLists.txt)
