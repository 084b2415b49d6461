# The renderer: three libraries and the command-line program.
#   shading/  pbls_shading  samplers, materials (BSDFs), lights
#   imaging/  pbls_imaging  images, OpenColorIO display, EXR/PNG, image diff
#   tracing/  pbls_render   Embree scene, level-set user geometry, cameras,
#                           film, integrators, scene files, sequences
#   app/      pbls          the program (thin subcommand files)
# Public headers of all three live in include/render/.
find_package(nlohmann_json 3 REQUIRED)
find_package(embree 3 REQUIRED)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
pkg_check_modules(OCIO REQUIRED IMPORTED_TARGET OpenColorIO)

add_subdirectory(shading)
add_subdirectory(imaging)
add_subdirectory(tracing)

add_executable(pbls
  app/main.cpp
  app/cli.cpp
  app/bench_core.cpp
  app/bench_convert.cpp
  app/convert.cpp
  app/diff.cpp
  app/interchange.cpp
  app/render.cpp
  app/bench_render.cpp
  app/bench_evolution.cpp
  app/bench_poisson.cpp
  app/bench_vs_openvdb.cpp
  app/openvdb_reference.cpp
)
target_include_directories(pbls PRIVATE app)
# Where the mesh tests keep the fetched CGAL meshes; `pbls bench convert` uses
# the armadillo from there when present.
target_compile_definitions(pbls PRIVATE PBLS_MESH_DATA_DIR="${PROJECT_BINARY_DIR}/test-data/cgal-meshes")
target_link_libraries(pbls PRIVATE pbls::core pbls::mesh pbls::vdb pbls::render pbls::imaging
                      nlohmann_json::nlohmann_json TBB::tbb pbls_options)
# bench render and bench vs-openvdb run OpenVDB's own tools for comparison
# (openvdb_reference.cpp is the only file that includes OpenVDB).
target_link_libraries(pbls PRIVATE OpenVDB::openvdb)
