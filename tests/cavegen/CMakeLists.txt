cavern_add_test(NAME cavegen_tests SOURCES cavegen_test.cpp mesh_check.cpp LIBRARIES TBB::tbb)
cavern_add_test(NAME cavegen_slow_tests SOURCES cavegen_paper_test.cpp mesh_check.cpp LABELS slow)
# Writes the committed primitive assets: cavegen_make_assets /path/to/assets/worlds
add_executable(cavegen_make_assets make_assets.cpp)
target_link_libraries(cavegen_make_assets PRIVATE cavern_engine cavern_warnings)
