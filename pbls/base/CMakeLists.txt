# pbls::base: what every other library needs and nothing more (the C++
# standard library only): pbls::Error, the seeded random numbers, atomic file
# writes, timing, the search path for the data files scenes name, the
# memory check of large allocations, the SIGINT flag, and the tables that
# register each family of kinds.
add_library(pbls_base STATIC atomic_file.cpp data_path.cpp interrupt.cpp memory.cpp)
add_library(pbls::base ALIAS pbls_base)
target_include_directories(pbls_base PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pbls_base PRIVATE pbls_options)
