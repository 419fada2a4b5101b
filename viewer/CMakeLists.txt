# The viewer: headless EGL rendering of run folders (`cavern render`) and matplotlib plots
# (`cavern plot`). Heavy headers stay in their own sources: GL/EGL in gl_renderer.cpp, assimp in
# mesh_load.cpp, OctoMap in octomap_load.cpp.
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
find_package(PNG REQUIRED)

add_library(cavern_viewer STATIC
  commands.cpp
  font.cpp
  gl_renderer.cpp
  image_io.cpp
  mesh_load.cpp
  octomap_load.cpp
  plot_runner.cpp
  render_run.cpp
  run_data.cpp
  scene.cpp)
target_include_directories(cavern_viewer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..
                                         PRIVATE ${PROJECT_SOURCE_DIR}/engine)
target_link_libraries(cavern_viewer
  PUBLIC cavern_engine CLI11::CLI11
  PRIVATE cavern_warnings OpenGL::OpenGL OpenGL::EGL PNG::PNG assimp::assimp octomap)
# plot.py is found next to the executable's share folder when installed, else in the source tree.
target_compile_definitions(cavern_viewer PRIVATE
  CAVERN_VIEWER_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
  CAVERN_INSTALL_DATADIR="${CMAKE_INSTALL_DATADIR}")
install(FILES plot.py DESTINATION ${CMAKE_INSTALL_DATADIR}/cavern)
