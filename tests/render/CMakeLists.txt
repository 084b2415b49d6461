# Test suite of the renderer proper (pbls_add_test_suite, see tests/CMakeLists.txt).
pbls_add_test_suite(test_render
  test_intersection.cpp
  test_scene.cpp
  test_film_camera.cpp
  test_furnace.cpp
  test_regression.cpp
  test_scene_file.cpp
  test_sequence.cpp
  test_pipeline.cpp
  test_data_path.cpp
  test_segment_dolbow.cpp
)
target_link_libraries(test_render PRIVATE pbls::render pbls::imaging pbls::shading pbls::core pbls::evolution pbls::io TBB::tbb)
# test_scene_file and test_data_path run the program on bad scenes;
# test_data_path runs the mesh fetch script with CMake in its print mode.
add_dependencies(test_render pbls)
# test_segment_dolbow tests the marcher's private gather (renderer/tracing/segment_dolbow.h).
target_include_directories(test_render PRIVATE ${PROJECT_SOURCE_DIR}/renderer/tracing)
target_compile_definitions(test_render PRIVATE PBLS_CMAKE_COMMAND="${CMAKE_COMMAND}")
