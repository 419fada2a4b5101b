cavern_add_test(NAME world_tests
  SOURCES test_bullet_abi.cpp test_world_load.cpp test_lidar.cpp test_obstacles.cpp
          test_monitor.cpp
  LIBRARIES PkgConfig::BULLET
  LABELS world)
