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
  app/bench_evolution.cpp
)
target_include_directories(pbls PRIVATE app)
target_link_libraries(pbls PRIVATE pbls::core nlohmann_json::nlohmann_json pbls_options)
