# Test suite of this module (pbls_add_test_suite, see tests/CMakeLists.txt).
# Real meshes come from Debian's libcgal-demo package. Every build checks
# that they are in <default data folder>/cgal, where the data search path
# finds them (pbls/base/data_path.h), and fetches them there when they are
# not (fetch_cgal_meshes.cmake: quick and quiet when they are there). The
# stamp records the last outcome; after a failed fetch (offline) the tests
# that need a mesh fall back to generated ones, test_shipped is skipped, and
# the next build tries again.
set(cgal_stamp "${PROJECT_BINARY_DIR}/test-data/cgal-meshes.stamp")
add_custom_target(cgal_meshes
  COMMAND "${CMAKE_COMMAND}" -DSTAMP=${cgal_stamp} -P "${CMAKE_CURRENT_SOURCE_DIR}/fetch_cgal_meshes.cmake"
  BYPRODUCTS "${cgal_stamp}"
  COMMENT "CGAL meshes: checking the default data folder (apt-get download libcgal-demo if absent)"
  VERBATIM)

pbls_add_test_suite(test_mesh
  test_mesh_io.cpp
  test_mesh_repair.cpp
  test_bvh.cpp
  test_winding.cpp
  test_convert.cpp
  test_accuracy.cpp
)
target_link_libraries(test_mesh PRIVATE pbls::mesh pbls::testing)
add_dependencies(test_mesh cgal_meshes)
