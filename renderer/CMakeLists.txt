# The renderer: three libraries, the command-line layer, the benchmarks and
# the program. Each library keeps its public headers in its own include root
# (<lib>/include/render/<lib>/), so a target sees only the headers of the
# libraries it links.
#   shading/  pbls::shading  samplers, warps, materials (BSDFs), lights      -> pbls::base
#   imaging/  pbls::imaging  images, OpenColorIO display, EXR/PNG, image diff -> pbls::base
#   tracing/  pbls::render   Embree scene, level-set user geometry, cameras,
#                            film, integrators, scene files, the pipeline
#                            of one job (pipeline.h), sequences              -> the above, pbls::core, ::evolution, ::mesh
#   cli/      pbls::cli      command-line options shared by commands and benchmarks
#   bench/    pbls::bench    `pbls bench NAME`: benchmarks and the in-run OpenVDB reference
#   app/      pbls           the program: one file per subcommand
find_package(nlohmann_json 3 REQUIRED)
find_package(embree 3 REQUIRED)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
pkg_check_modules(OCIO REQUIRED IMPORTED_TARGET OpenColorIO)

add_subdirectory(shading)
add_subdirectory(imaging)
add_subdirectory(tracing)
add_subdirectory(cli)
add_subdirectory(bench)
add_subdirectory(app)
