# World, LIDAR, obstacle queries and the ground-truth monitor.
# Bullet, FCL and assimp headers stay in their own translation units (see world_internal.hpp).
target_sources(cavern_engine PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/world.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/mesh_io.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/bullet_mesh.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/fcl_mesh.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/lidar.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/obstacles.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/monitor.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/synthetic.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/bench_lidar.cpp)
target_link_libraries(cavern_engine PUBLIC nanoflann::nanoflann
                      PRIVATE PkgConfig::BULLET fcl assimp::assimp)
