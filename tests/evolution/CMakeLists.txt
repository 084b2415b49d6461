# Surface evolution: signed distance upkeep, advection, resampling, flows,
# CSG, volume, the Simulation driver.
pbls_add_test_suite(test_evolution
  test_advection.cpp
  test_csg.cpp
  test_fluid_surface.cpp
  test_marching.cpp
  test_normal_flow.cpp
  test_resampling.cpp
  test_simulation.cpp
  test_topology.cpp
  test_velocity_field.cpp
  test_volume.cpp
  test_regenerate.cpp
)
target_link_libraries(test_evolution PRIVATE pbls::evolution pbls::testing)
