cavern_add_test(NAME engine_tests SOURCES
  plugin_loader_test.cpp scenario_validation_test.cpp run_test.cpp json_io_test.cpp
  unknown_space_test.cpp coverage_test.cpp cave_cache_test.cpp)
add_dependencies(engine_tests cavern_fixtures)
