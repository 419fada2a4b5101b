# Cave generator (OpenVDB level sets). OpenVDB's headers are only included by vdb.cpp.
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(OpenVDB REQUIRED)
# Make the imported targets visible to the targets that link cavern_engine (app, tests).
foreach(_t OpenVDB::openvdb TBB::tbb)
  if(TARGET ${_t})
    set_target_properties(${_t} PROPERTIES IMPORTED_GLOBAL TRUE)
  endif()
endforeach()
target_sources(cavern_engine PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/cavegen.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/layout.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/vdb.cpp)
target_link_libraries(cavern_engine PRIVATE OpenVDB::openvdb TBB::tbb)
# With the project's -fvisibility=hidden, OpenVDB's template statics (e.g. Tree::sTreeTypeName)
# instantiated here no longer bind to libopenvdb's copies and openvdb::initialize() crashes on
# a null tree-type name (reproduced with a 3-line program). Default visibility for this file.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/vdb.cpp TARGET_DIRECTORY cavern_engine PROPERTIES
  COMPILE_OPTIONS "-fvisibility=default;-fno-visibility-inlines-hidden")
