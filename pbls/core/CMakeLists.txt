# pbls::core: the representation of thesis ch. 2. Point clouds, the Wendland
# kernel, the cell grid, MLS quadratic fits, Dolbow interpolation, curvature
# of a quadratic, analytic shapes and their sampling; the run-time choice of
# the AVX2+FMA kernels (simd.h).
add_library(pbls_core STATIC
  grid.cpp
  level_set.cpp
  mls.cpp
  point_cloud.cpp
  sampling.cpp
  shapes.cpp
  simd.cpp
)
add_library(pbls::core ALIAS pbls_core)
target_include_directories(pbls_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pbls_core PUBLIC pbls::base Eigen3::Eigen TBB::tbb PRIVATE pbls_options)
target_compile_options(pbls_core PUBLIC $<$<CONFIG:Release>:-DEIGEN_NO_DEBUG>)
