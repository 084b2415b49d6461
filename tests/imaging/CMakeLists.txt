# Test suite of renderer/imaging (pbls_add_test_suite, see tests/CMakeLists.txt).
pbls_add_test_suite(test_imaging
  test_exr_io.cpp
  test_display.cpp
  test_atomic_write.cpp
  test_statistics.cpp
  test_diff.cpp
  test_diff_cli.cpp
  test_plot.cpp
)
# OpenImageIO directly: the tests look at the files themselves (channel
# names, raw 8-bit values), not only through the library. pkg-config's
# imported targets are local to the directory that made them.
pkg_check_modules(TEST_OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
target_link_libraries(test_imaging PRIVATE pbls::imaging PkgConfig::TEST_OIIO)
# The CLI tests run the built program.
target_compile_definitions(test_imaging PRIVATE PBLS_EXE="$<TARGET_FILE:pbls>")
add_dependencies(test_imaging pbls)
