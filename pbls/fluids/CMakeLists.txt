# pbls::fluids: the particle-fluid chapter (thesis ch. 7): the MLS Poisson
# solve with Dirichlet, periodic and wall (ghost point) boundaries, the
# two-phase density blend, the smoothed approximate projection, the particle
# state (particles.h), the time stepper, the weakly compressible fluid and the
# post-solve filter. The particle fluid (fluid_solver.h) is implemented by
# fluid_solver*.cpp around the private fluid_solver_impl.h.
add_library(pbls_fluids STATIC poisson.cpp particles.cpp stepper.cpp weakly_compressible.cpp filter.cpp
            boundaries.cpp projection.cpp fluid_solver.cpp fluid_solver_checks.cpp fluid_solver_neighbors.cpp
            fluid_solver_walls.cpp fluid_solver_step.cpp fluid_solver_periodic.cpp fluid_validation.cpp)
add_library(pbls::fluids ALIAS pbls_fluids)
target_include_directories(pbls_fluids PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pbls_fluids PUBLIC pbls::core PRIVATE pbls_options)
