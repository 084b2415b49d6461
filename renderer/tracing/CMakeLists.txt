# pbls::render — Embree scene, level-set user geometry, cameras, film,
# integrators, scene files (which read and convert meshes through pbls::mesh,
# public because Scene::add_mesh takes its TriangleMesh, and import OpenVDB
# grids through pbls::io), the render pipeline of one job (pipeline.h),
# sequences. Embree's headers are
# included by scene.cpp only and nlohmann-json's by the scene-file reader
# (json_document.h), to keep compile times down.
add_library(pbls_render STATIC
  camera.cpp
  film.cpp
  json_document.cpp
  level_set_geometry.cpp
  path_tracer.cpp
  pipeline.cpp
  renderer.cpp
  scene.cpp
  scene_file.cpp
  scene_fluid.cpp
  scene_sequence.cpp
  scene_shapes.cpp
  segment_dolbow.cpp
  sequence.cpp
)
add_library(pbls::render ALIAS pbls_render)
target_include_directories(pbls_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pbls_render
  PUBLIC pbls::core pbls::evolution pbls::mesh pbls::shading pbls::imaging Eigen3::Eigen
  PRIVATE pbls::io pbls::fluids embree nlohmann_json::nlohmann_json TBB::tbb pbls_options)
