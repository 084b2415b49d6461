# pbls::render — Embree scene, level-set user geometry, cameras, film,
# integrators, scene files. Embree's headers are included by scene.cpp only
# and nlohmann-json's by the scene-file reader, to keep compile times down.
find_package(assimp REQUIRED)

add_library(pbls_render STATIC
  level_set_geometry.cpp
  mesh.cpp
  scene.cpp
)
add_library(pbls::render ALIAS pbls_render)
target_include_directories(pbls_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/../include)
target_link_libraries(pbls_render
  PUBLIC pbls::core Eigen3::Eigen
  PRIVATE embree assimp::assimp TBB::tbb pbls_options)
