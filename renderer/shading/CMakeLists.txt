# pbls::shading — samplers, warps, materials (BSDFs) and lights.
add_library(pbls_shading STATIC
  sampler.cpp
  distribution.cpp
  fresnel.cpp
  diffuse.cpp
  dielectric.cpp
  conductor.cpp
  plastic.cpp
  quad_light.cpp
  sphere_light.cpp
  sun_light.cpp
  constant_environment.cpp
  environment_map.cpp
)
add_library(pbls::shading ALIAS pbls_shading)
target_include_directories(pbls_shading PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pbls_shading
  PUBLIC pbls::base Eigen3::Eigen
  PRIVATE PkgConfig::OIIO pbls_options)
