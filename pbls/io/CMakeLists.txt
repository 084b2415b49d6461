# pbls::io: interchange. PLY point caches (the format of sequence frames),
# OpenVDB level-set grids in and out, and the zero set as a mesh file through
# OpenVDB's mesher and assimp's exporter, velocity fields from OpenVDB vector
# grids and PLY points (velocity.h). OpenVDB and assimp stay private.
add_library(pbls_io STATIC ply.cpp vdb.cpp vdb_check.cpp velocity.cpp)
add_library(pbls::io ALIAS pbls_io)
target_include_directories(pbls_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pbls_io PUBLIC pbls::core pbls::evolution PRIVATE OpenVDB::openvdb assimp::assimp pbls_options)
