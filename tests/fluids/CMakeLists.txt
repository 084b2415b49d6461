# Particle fluids (thesis ch. 7): MLS Poisson solve, walls and two phases,
# approximate projection and its spectrum.
pbls_add_test_suite(test_fluids
  test_poisson.cpp
  test_projection.cpp
  test_boundaries.cpp
  test_particles.cpp
  test_stepper.cpp
  test_standing_column.cpp
  test_filter.cpp
  test_fluid_solver.cpp
)
target_link_libraries(test_fluids PRIVATE pbls::fluids pbls::evolution)
