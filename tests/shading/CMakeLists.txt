# Test suites of the shading library (samplers, warps, materials, lights).
#
# Debian's OpenImageIO loads about 260 shared libraries, which costs ~0.4 s
# of CPU at every process start, and ctest starts one process per test
# case. So the cases that need no image file run in test_shading, linked
# with --as-needed so that OpenImageIO is dropped (nothing in them
# references the environment map's loader); the environment-map cases,
# which write and read EXR files, run in test_shading_environment.
# `ctest -R test_shading` runs both.
pbls_add_test_suite(test_shading
  chi_square.cpp
  test_sampler.cpp
  test_warp.cpp
  test_material_sampling.cpp
  test_material_properties.cpp
  test_rough_dielectric.cpp
  test_lights.cpp
  test_parameters.cpp
)
target_link_libraries(test_shading PRIVATE pbls::shading)
target_link_options(test_shading PRIVATE -Wl,--as-needed)

# The imported target of OpenImageIO is local to renderer/; look it up here.
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
pbls_add_test_suite(test_shading_environment
  chi_square.cpp
  test_environment_map.cpp
)
target_link_libraries(test_shading_environment PRIVATE pbls::shading PkgConfig::OIIO)
