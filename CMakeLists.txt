cmake_minimum_required(VERSION 3.25)
project(cavern VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Scenario testbed for safety filters on exploring aerial robots")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
# Hidden symbols by default: plugins export only their entry symbol.
set(CMAKE_CXX_VISIBILITY_PRESET hidden)
set(CMAKE_VISIBILITY_INLINES_HIDDEN ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CAVERN_WERROR "Treat warnings as errors (CI turns this on)" OFF)
option(CAVERN_BUILD_TESTS "Build the GoogleTest suites and benchmarks" ON)
# Developer aid: folder names (engine areas, plugins, test suites) to leave out of the build.
set(CAVERN_SKIP "" CACHE STRING "Semicolon-separated folder names to skip")
set(CAVERN_SANITIZE "" CACHE STRING "Sanitizers: '', 'address,undefined' or 'thread'")

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(CavernOptions)
include(CavernDeps)
include(CavernPlugin)
include(GNUInstallDirs)

set(CAVERN_PLUGIN_DIR ${CMAKE_BINARY_DIR}/lib/cavern/plugins)
set(CAVERN_INSTALL_PLUGIN_DIR ${CMAKE_INSTALL_LIBDIR}/cavern/plugins)

add_subdirectory(engine)

# Every plugin folder plugins/<kind>/<name>/ with a CMakeLists.txt is one plugin.
cavern_add_subdirs(${CMAKE_CURRENT_SOURCE_DIR}/plugins/*/*/CMakeLists.txt)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/viewer/CMakeLists.txt AND NOT viewer IN_LIST CAVERN_SKIP)
  add_subdirectory(viewer)
endif()
# The command line last: it links every optional part that exists (e.g. cavern_viewer).
add_subdirectory(engine/app)

if(CAVERN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

include(CavernInstall)
