# The point-based level-set libraries. No Embree, no renderer. Each folder is
# one library with its own include root (<lib>/include/pbls/<lib>/), so a
# header is visible only to targets that link its library: an include of a
# library that a target does not declare fails to compile.
#
#   base/       pbls::base       errors, random numbers, atomic files, timing, data search path,
#                                type tables (std only)
#   core/       pbls::core       point clouds, kernel, cell grid, MLS fits, Dolbow
#                                interpolation, quadratics and curvature, analytic shapes, sampling
#   evolution/  pbls::evolution  marching, reinitialisation, advection, resampling,
#                                CSG, normal and mean-curvature flow, volume, simulation driver
#   io/         pbls::io         PLY point caches, OpenVDB grids and meshes out
#   mesh/       pbls::mesh       triangle meshes: loading, repair, BVH, winding numbers,
#                                distance, sizing, sampling, conversion to level sets
#   fluids/     pbls::fluids     the fluid chapter: MLS Poisson solve, approximate projection
#   testing/    pbls::testing    accuracy against analytic shapes, for tests and benchmarks (no shipped library links it)
add_subdirectory(base)
add_subdirectory(core)
add_subdirectory(evolution)
add_subdirectory(io)
add_subdirectory(mesh)
add_subdirectory(fluids)
add_subdirectory(testing)
