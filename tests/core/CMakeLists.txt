pbls_add_test_suite(test_core
  test_kernel.cpp
  test_grid.cpp
  test_mls.cpp
  test_convergence.cpp
  test_degenerate.cpp
  test_ply.cpp
  test_type_table.cpp
  test_simd.cpp
  test_fit_storage.cpp
  test_release.cpp
)
target_link_libraries(test_core PRIVATE pbls::core pbls::io pbls::testing)
