# pbls::mesh: triangle meshes to point-based level sets (thesis ch. 5):
# loading through assimp, repair, BVH, generalised winding numbers, distance,
# sizing, adaptive sampling, conversion (cached as PLY through pbls::io), and
# meshes generated from analytic shapes.
add_library(pbls_mesh STATIC
  accuracy.cpp
  bvh.cpp
  convert.cpp
  distance.cpp
  generate.cpp
  mesh.cpp
  mesh_precheck.cpp
  repair.cpp
  sampling.cpp
  sizing.cpp
  winding.cpp
)
add_library(pbls::mesh ALIAS pbls_mesh)
target_include_directories(pbls_mesh PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pbls_mesh PUBLIC pbls::core pbls::io PRIVATE assimp::assimp pbls_options)
