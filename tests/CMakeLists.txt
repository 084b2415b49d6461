# One doctest executable per module; doctest_discover_tests registers every
# TEST_CASE with ctest so that `ctest -j` spreads them over the cores.
include(doctest)

add_library(pbls_test_main STATIC test_main.cpp)
target_link_libraries(pbls_test_main PUBLIC doctest::doctest)
# test_skip.h, for every suite.
target_include_directories(pbls_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

# pbls_add_test_suite(NAME sources...): a doctest executable registered with
# ctest, test names prefixed by the suite name. PBLS_SOURCE_DIR and
# PBLS_BINARY_DIR let tests find scenes, reference images and build outputs.
# Tests run with PBLS_CACHE_DIR set to <build>/test-cache. A test that
# prints "skipping this test: " (PBLS_SKIP_TEST, test_skip.h) is reported by
# ctest as skipped.
function(pbls_add_test_suite name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE pbls_test_main pbls_options)
  target_compile_definitions(${name} PRIVATE PBLS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             PBLS_BINARY_DIR="${PROJECT_BINARY_DIR}")
  # Mesh conversions a test triggers through the default cache stay in the
  # build tree, never in the user's ~/.cache.
  doctest_discover_tests(${name} TEST_PREFIX "${name}: "
                         PROPERTIES ENVIRONMENT "PBLS_CACHE_DIR=${PROJECT_BINARY_DIR}/test-cache"
                                    SKIP_REGULAR_EXPRESSION "skipping this test: ")
endfunction()

add_subdirectory(core)
add_subdirectory(shading)
add_subdirectory(imaging)
add_subdirectory(render)
add_subdirectory(evolution)
add_subdirectory(mesh)
add_subdirectory(vdb)
add_subdirectory(sources)
add_subdirectory(fluids)
add_subdirectory(cli)
