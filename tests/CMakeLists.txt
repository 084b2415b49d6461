# One doctest executable per module; doctest_discover_tests registers every
# TEST_CASE with ctest so that `ctest -j` spreads them over the cores.
include(doctest)

add_library(pbls_test_main STATIC test_main.cpp)
target_link_libraries(pbls_test_main PUBLIC doctest::doctest)

function(pbls_add_test_suite name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE pbls_test_main pbls_options)
  target_compile_definitions(${name} PRIVATE PBLS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             PBLS_BINARY_DIR="${PROJECT_BINARY_DIR}")
  doctest_discover_tests(${name} TEST_PREFIX "${name}: ")
endfunction()

pbls_add_test_suite(test_core
  core/test_kernel.cpp
  core/test_grid.cpp
  core/test_mls.cpp
  core/test_convergence.cpp
  core/test_degenerate.cpp
)
target_link_libraries(test_core PRIVATE pbls::core)
