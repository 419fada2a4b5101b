# constant_velocity's command, and frontier_explorer's OctoMap of every scan (its mapper source
# is compiled in here too: the plugin folders are configured in alphabetical order).
cavern_add_plugin(NAME constant_velocity_mapped KIND planner
  SOURCES plugin.cpp ${PROJECT_SOURCE_DIR}/plugins/planners/frontier_explorer/octo_map.cpp
  LIBRARIES octomap octomath)
target_include_directories(cavern_plugin_constant_velocity_mapped PRIVATE ${PROJECT_SOURCE_DIR}/plugins)
