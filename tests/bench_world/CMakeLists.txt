# `bench_world`: the LIDAR benchmark (same function `cavern bench lidar` calls).
add_executable(bench_world bench_world.cpp)
target_link_libraries(bench_world PRIVATE cavern_engine cavern_warnings)
