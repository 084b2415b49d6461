# pbls::core — the point-based level set library. No Embree, no renderer.
add_library(pbls_core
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
