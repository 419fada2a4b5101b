# cavern_add_plugin(NAME <name> KIND <vehicle|backup|filter|planner> SOURCES ...
#                   [INTERVAL_SOURCES ...] [LIBRARIES ...])
# One MODULE library per plugin, written to the build's plugin folder as <name>.so.
function(cavern_add_plugin)
  cmake_parse_arguments(P "" "NAME;KIND" "SOURCES;INTERVAL_SOURCES;LIBRARIES" ${ARGN})
  set(_t cavern_plugin_${P_NAME})
  add_library(${_t} MODULE ${P_SOURCES} ${P_INTERVAL_SOURCES})
  if(P_INTERVAL_SOURCES)
    cavern_interval_sources(${P_INTERVAL_SOURCES})
  endif()
  target_link_libraries(${_t} PRIVATE cavern_sdk cavern_warnings ${P_LIBRARIES})
  set_target_properties(${_t} PROPERTIES PREFIX "" OUTPUT_NAME ${P_NAME}
                        LIBRARY_OUTPUT_DIRECTORY ${CAVERN_PLUGIN_DIR})
  target_link_options(${_t} PRIVATE -Wl,--no-undefined)
  install(TARGETS ${_t} LIBRARY DESTINATION ${CAVERN_INSTALL_PLUGIN_DIR})
  set_property(GLOBAL APPEND PROPERTY CAVERN_PLUGINS ${_t})
endfunction()
