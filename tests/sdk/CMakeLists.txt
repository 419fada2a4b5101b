add_test(NAME sdk.out_of_tree_plugin
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/out_of_tree_test.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(sdk.out_of_tree_plugin PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)
