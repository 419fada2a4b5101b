# The algorithm sources are listed once here and compiled into the plugin and into the
# exploration tests and benchmark (tests/exploration).
set(CAVERN_FRONTIER_EXPLORER_SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/octo_map.cpp ${CMAKE_CURRENT_SOURCE_DIR}/frontiers.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/astar.cpp ${CMAKE_CURRENT_SOURCE_DIR}/spline.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/tour.cpp ${CMAKE_CURRENT_SOURCE_DIR}/explorer.cpp
    CACHE INTERNAL "frontier_explorer algorithm sources")
cavern_add_plugin(NAME frontier_explorer KIND planner
  SOURCES plugin.cpp ${CAVERN_FRONTIER_EXPLORER_SOURCES}
  LIBRARIES octomap octomath)
target_include_directories(cavern_plugin_frontier_explorer PRIVATE ${PROJECT_SOURCE_DIR}/plugins)
