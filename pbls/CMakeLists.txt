# pbls::core — the point-based level set library. No Embree, no renderer.
add_library(pbls_core STATIC
  src/accuracy.cpp
  src/advection.cpp
  src/atomic_file.cpp
  src/csg.cpp
  src/grid.cpp
  src/level_set.cpp
  src/marching.cpp
  src/mls.cpp
  src/normal_flow.cpp
  src/ply.cpp
  src/point_cloud.cpp
  src/poisson.cpp
  src/reinitialize.cpp
  src/resampling.cpp
  src/sampling.cpp
  src/shapes.cpp
  src/simulation.cpp
  src/surface_samples.cpp
  src/velocity_field.cpp
  src/volume.cpp
)
add_library(pbls::core ALIAS pbls_core)
target_include_directories(pbls_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pbls_core PUBLIC Eigen3::Eigen TBB::tbb PRIVATE pbls_options)
target_compile_options(pbls_core PUBLIC $<$<CONFIG:Release>:-DEIGEN_NO_DEBUG>)

# pbls::mesh — triangle meshes to point-based level sets (thesis ch. 5):
# loading (assimp), repair, BVH, winding numbers, adaptive sampling.
add_library(pbls_mesh STATIC
  src/mesh.cpp
  src/mesh_accuracy.cpp
  src/mesh_bvh.cpp
  src/mesh_convert.cpp
  src/mesh_distance.cpp
  src/mesh_generate.cpp
  src/mesh_repair.cpp
  src/mesh_sampling.cpp
  src/mesh_sizing.cpp
  src/winding.cpp
)
add_library(pbls::mesh ALIAS pbls_mesh)
target_link_libraries(pbls_mesh PUBLIC pbls_core PRIVATE assimp::assimp pbls_options)

# pbls::vdb — interchange with OpenVDB (level-set grids in and out, meshing
# of the zero set through OpenVDB's mesher, mesh files through assimp).
add_library(pbls_vdb STATIC src/vdb.cpp)
add_library(pbls::vdb ALIAS pbls_vdb)
target_link_libraries(pbls_vdb PUBLIC pbls_core PRIVATE OpenVDB::openvdb assimp::assimp pbls_options)
