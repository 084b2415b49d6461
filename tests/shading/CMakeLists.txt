# Test suite of the shading library (samplers, warps, materials, lights).
# OpenImageIO writes the environment maps the tests load; its imported
# target is local to renderer/, so it is looked up again here.
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)

pbls_add_test_suite(test_shading
  chi_square.cpp
  test_sampler.cpp
  test_warp.cpp
  test_material_sampling.cpp
  test_material_properties.cpp
  test_lights.cpp
  test_environment_map.cpp
  test_parameters.cpp
)
target_link_libraries(test_shading PRIVATE pbls::shading PkgConfig::OIIO)
