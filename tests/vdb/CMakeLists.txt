pbls_add_test_suite(test_vdb test_vdb.cpp test_vdb_velocity.cpp)
target_link_libraries(test_vdb PRIVATE pbls::io pbls::evolution pbls::core pbls::testing OpenVDB::openvdb assimp::assimp)
# OpenVDB's own command-line tools (Debian's libopenvdb-tools), when present,
# make and read files independently of our code.
find_program(PBLS_VDB_TOOL vdb_tool)
find_program(PBLS_VDB_PRINT vdb_print)
target_compile_definitions(test_vdb PRIVATE PBLS_VDB_TOOL="${PBLS_VDB_TOOL}" PBLS_VDB_PRINT="${PBLS_VDB_PRINT}")
