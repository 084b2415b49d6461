# pbls::fluids: the particle-fluid chapter (thesis ch. 7): the MLS Poisson
# solve with Dirichlet, periodic and wall (ghost point) boundaries, the
# two-phase density blend, the smoothed approximate projection, the particle
# state (particles.h), the time stepper, the weakly compressible fluid and the
# post-solve filter.
add_library(pbls_fluids STATIC poisson.cpp particles.cpp stepper.cpp weakly_compressible.cpp filter.cpp
            boundaries.cpp projection.cpp
            # STAND-IN for fluid_solver.cpp (another branch); the lead replaces it at the merge.
            fluid_solver_standin.cpp)
add_library(pbls::fluids ALIAS pbls_fluids)
target_include_directories(pbls_fluids PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pbls_fluids PUBLIC pbls::core PRIVATE pbls_options)
