if(NOT CAVERN_FRONTIER_EXPLORER_SOURCES)
  return()  # the plugin folder is skipped
endif()
set(_fe ${PROJECT_SOURCE_DIR}/plugins/planners/frontier_explorer)
cavern_add_test(NAME exploration_test
  SOURCES planner_parts_test.cpp mapping_test.cpp closed_loop_test.cpp
          ${CAVERN_FRONTIER_EXPLORER_SOURCES} ${_fe}/plugin.cpp
  LIBRARIES octomap octomath
  LABELS exploration)

# Mapping CPU per scan and per simulated second, each insert policy against plain
# insertPointCloud of the full scan, in one run (cavern bench mapping can run this).
if(benchmark_FOUND)
  add_executable(cavern_bench_mapping bench_mapping.cpp ${CAVERN_FRONTIER_EXPLORER_SOURCES})
  target_link_libraries(cavern_bench_mapping PRIVATE cavern_sdk cavern_warnings
                        benchmark::benchmark octomap octomath)
  target_include_directories(cavern_bench_mapping PRIVATE ${PROJECT_SOURCE_DIR}/tests
                             ${PROJECT_SOURCE_DIR}/plugins)
  set_target_properties(cavern_bench_mapping PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endif()

# A* on a run's saved map.bt, the memo of cell states against reading the map per lookup.
add_executable(cavern_bench_astar bench_astar.cpp ${CAVERN_FRONTIER_EXPLORER_SOURCES})
target_link_libraries(cavern_bench_astar PRIVATE cavern_sdk cavern_warnings octomap octomath)
target_include_directories(cavern_bench_astar PRIVATE ${PROJECT_SOURCE_DIR}/tests
                           ${PROJECT_SOURCE_DIR}/plugins)
set_target_properties(cavern_bench_astar PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
