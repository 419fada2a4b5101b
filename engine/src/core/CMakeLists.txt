target_sources(cavern_engine PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/errors.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/json_io.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/plugins.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/scenario.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/sensing_null.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/sensing_world.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/cave_cache.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/coverage.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/sim.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/unknown_space.cpp)
