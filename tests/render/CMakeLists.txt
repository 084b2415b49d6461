# Test suite of the renderer proper (pbls_add_test_suite, see tests/CMakeLists.txt).
pbls_add_test_suite(test_render
  test_intersection.cpp
  test_scene.cpp
  test_film_camera.cpp
  test_furnace.cpp
  test_regression.cpp
  test_scene_file.cpp
  test_sequence.cpp
  test_fluid_scene.cpp
  test_pipeline.cpp
  test_data_path.cpp
  test_segment_dolbow.cpp
  test_motion_blur.cpp
)
target_link_libraries(test_render PRIVATE pbls::render pbls::imaging pbls::shading pbls::core pbls::evolution pbls::io pbls::fluids TBB::tbb)
# test_scene_file and test_data_path run the program on bad scenes;
# test_data_path runs the mesh fetch script with CMake in its print mode.
add_dependencies(test_render pbls)
# test_segment_dolbow tests the marcher's private gather (renderer/tracing/segment_dolbow.h).
target_include_directories(test_render PRIVATE ${PROJECT_SOURCE_DIR}/renderer/tracing)
target_compile_definitions(test_render PRIVATE PBLS_CMAKE_COMMAND="${CMAKE_COMMAND}")

# Every shipped scene (scenes/*.json, found again whenever one is added),
# rendered small by the program: stills once, sequences for their first two
# frames and then again to check that they resume (render_shipped.sh). The
# sanitizer build skips the scenes that convert a CGAL mesh at the scene's
# spacing (minutes at -O1 with ASan), and says so.
file(GLOB shipped_scenes CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/scenes/*.json")
set(mesh_scenes "")
if(NOT CMAKE_BUILD_TYPE STREQUAL "Release")
  set(mesh_scenes "MESH_SCENES=skip")
endif()
foreach(scene IN LISTS shipped_scenes)
  get_filename_component(stem "${scene}" NAME_WE)
  set(name "pbls render: shipped scene ${stem}.json, small")
  add_test(NAME "${name}"
           COMMAND sh "${CMAKE_CURRENT_SOURCE_DIR}/render_shipped.sh" $<TARGET_FILE:pbls> "${scene}"
                   "${CMAKE_CURRENT_BINARY_DIR}/shipped/${stem}")
  set_tests_properties("${name}" PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900
                       ENVIRONMENT "PBLS_CACHE_DIR=${PROJECT_BINARY_DIR}/test-cache;${mesh_scenes}")
endforeach()

# A fluid sequence small enough for the sanitizer build (the shipped
# splash.json is its costliest scene, tests/sanitizers/slow_cases.txt):
# 360 particles, a wall-bounded tank open
# at the top, an obstacle, the free surface, motion blur, two frames and
# the resume, through the same script as the shipped scenes.
set(name "pbls render: a tiny fluid sequence with an obstacle, small")
add_test(NAME "${name}"
         COMMAND sh "${CMAKE_CURRENT_SOURCE_DIR}/render_shipped.sh" $<TARGET_FILE:pbls>
                 "${CMAKE_CURRENT_SOURCE_DIR}/scenes/fluid_tiny.json" "${CMAKE_CURRENT_BINARY_DIR}/shipped/fluid_tiny")
set_tests_properties("${name}" PROPERTIES TIMEOUT 600 ENVIRONMENT "PBLS_CACHE_DIR=${PROJECT_BINARY_DIR}/test-cache")

# Fault tests of the program (faults.sh): memory limits, a full file
# system, SIGKILL at random moments, SIGINT. Tiny renders, seconds each;
# the release build only (they test the program's behaviour, not its
# memory safety, and the sanitizer build's slower renders would stretch
# the kill timings).
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  foreach(fault memory disk kill sigint)
    set(name "pbls faults: ${fault}")
    add_test(NAME "${name}"
             COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/faults.sh" $<TARGET_FILE:pbls> "${PROJECT_SOURCE_DIR}/scenes"
                     "${CMAKE_CURRENT_BINARY_DIR}/faults/${fault}" ${fault} 12)
    set_tests_properties("${name}" PROPERTIES TIMEOUT 600
                         ENVIRONMENT "PBLS_CACHE_DIR=${PROJECT_BINARY_DIR}/test-cache")
  endforeach()
endif()

# Regression use by default: renders carry the variance layer, `pbls diff`
# passes two seeds and says when it must fall back (diff_default.sh).
add_test(NAME "pbls diff: two seeds of the default scene pass, its light off fails, no variance layer is named"
         COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/diff_default.sh" $<TARGET_FILE:pbls> "${PROJECT_SOURCE_DIR}/scenes"
                 "${CMAKE_CURRENT_BINARY_DIR}/diff_default")
set_tests_properties("pbls diff: two seeds of the default scene pass, its light off fails, no variance layer is named"
                     PROPERTIES TIMEOUT 600 ENVIRONMENT "PBLS_CACHE_DIR=${PROJECT_BINARY_DIR}/test-cache")

# Interchange: a fluid sequence's point cache read by Open3D (Debian's
# python3-open3d) holds the file's floats and free-fall velocities
# (open3d_cache.py); skipped when Open3D is not installed. Release only: it
# checks the file format, which the sanitizer build does not change.
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  set(name "pbls render: a fluid cache read by Open3D holds the particles and their velocities")
  add_test(NAME "${name}"
           COMMAND /usr/bin/python3 "${CMAKE_CURRENT_SOURCE_DIR}/open3d_cache.py" $<TARGET_FILE:pbls>
                   "${PROJECT_SOURCE_DIR}/scenes" "${CMAKE_CURRENT_BINARY_DIR}/open3d_cache")
  set_tests_properties("${name}" PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300
                       ENVIRONMENT "PBLS_CACHE_DIR=${PROJECT_BINARY_DIR}/test-cache")
endif()
