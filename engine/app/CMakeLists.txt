add_executable(cavern main.cpp)
target_link_libraries(cavern PRIVATE cavern_engine CLI11::CLI11 cavern_warnings)
set_target_properties(cavern PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
install(TARGETS cavern RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
