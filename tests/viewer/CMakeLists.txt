# Viewer tests: the renderer on a known scene, run-folder readers, and the render/plot commands.
# Renders stay tiny (<= 200x120, a few frames): the CI machine has 2 shared cores.
if(TARGET cavern_viewer)
  cavern_add_test(NAME viewer_tests
    SOURCES viewer_render_test.cpp viewer_cli_test.cpp
    LIBRARIES cavern_viewer
    LABELS viewer)
endif()
