# Test suite of this module (pbls_add_test_suite, see tests/CMakeLists.txt).
# Real meshes come from Debian's libcgal-demo package, fetched once into the
# build tree (fetch_cgal_meshes.cmake); without them the tests that need them
# fall back to generated meshes.
set(PBLS_CGAL_MESH_DIR "${PROJECT_BINARY_DIR}/test-data/cgal-meshes")
set(cgal_stamp "${PROJECT_BINARY_DIR}/test-data/cgal-meshes.stamp")
add_custom_command(
  OUTPUT "${cgal_stamp}"
  COMMAND "${CMAKE_COMMAND}" -DOUT_DIR=${PBLS_CGAL_MESH_DIR} -DSTAMP=${cgal_stamp}
          -P "${CMAKE_CURRENT_SOURCE_DIR}/fetch_cgal_meshes.cmake"
  COMMENT "Fetching CGAL test meshes (apt-get download libcgal-demo)"
  VERBATIM)
add_custom_target(cgal_meshes DEPENDS "${cgal_stamp}")

pbls_add_test_suite(test_mesh
  test_mesh_io.cpp
  test_mesh_repair.cpp
  test_bvh.cpp
  test_winding.cpp
  test_convert.cpp
  test_accuracy.cpp
)
target_link_libraries(test_mesh PRIVATE pbls::mesh pbls::testing)
target_compile_definitions(test_mesh PRIVATE PBLS_CGAL_MESH_DIR="${PBLS_CGAL_MESH_DIR}")
add_dependencies(test_mesh cgal_meshes)
