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

# Blender's Mantaflow on the Martin and Moyce dam break (docs/fluids.md
# sec. 5): the comparison script's own checks at 10 cells per a (about 20 s).
# Skipped when Blender is missing (CI does not install it).
add_test(NAME "fluids: Mantaflow dam break script (Blender)"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_blender_dam_break.sh
                 ${CMAKE_CURRENT_SOURCE_DIR}/blender_dam_break.py)
set_tests_properties("fluids: Mantaflow dam break script (Blender)" PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
