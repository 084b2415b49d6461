# Test suite of the level-set sources of scene files (pbls_add_test_suite,
# see tests/CMakeLists.txt): meshes converted at load and cached, OpenVDB
# grids imported, and silhouettes against Embree's own triangles. Uses the
# CGAL meshes that tests/mesh fetches (generated meshes without them) and
# OpenVDB's vdb_tool when installed (OpenVDB's library without it).
find_package(nlohmann_json 3 REQUIRED)
pbls_add_test_suite(test_sources
  test_mesh_source.cpp
  test_vdb_source.cpp
  test_silhouette.cpp
  test_shipped.cpp
)
target_link_libraries(test_sources PRIVATE pbls::render pbls::mesh pbls::io pbls::core OpenVDB::openvdb TBB::tbb
                      nlohmann_json::nlohmann_json)
target_compile_definitions(test_sources PRIVATE PBLS_VDB_TOOL="${PBLS_VDB_TOOL}")
add_dependencies(test_sources cgal_meshes pbls)
