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
# OpenVDB's inline functions guard shared static members with function-local once flags: with
# the project's hidden visibility our copies of those flags differ from libopenvdb's and
# openvdb::initialize() crashes on a null tree-type name. Default visibility for this file.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/vdb.cpp PROPERTIES
  COMPILE_OPTIONS "-fvisibility=default;-fno-visibility-inlines-hidden")
