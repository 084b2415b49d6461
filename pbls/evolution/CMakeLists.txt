# pbls::evolution: keeping and moving a signed distance field (thesis ch. 3
# and 4): surface samples, marching, PDE reinitialisation, velocity fields,
# advection, resampling, CSG, motion in the normal direction and by mean
# curvature, volume, and the simulation driver that sequences use.
add_library(pbls_evolution STATIC
  advection.cpp
  csg.cpp
  fluid_surface.cpp
  marching.cpp
  normal_flow.cpp
  reinitialize.cpp
  resampling.cpp
  simulation.cpp
  surface_samples.cpp
  topology.cpp
  velocity_field.cpp
  volume.cpp
)
add_library(pbls::evolution ALIAS pbls_evolution)
target_include_directories(pbls_evolution PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pbls_evolution PUBLIC pbls::core PRIVATE pbls_options)
