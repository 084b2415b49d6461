# pbls::base: what every other library needs and nothing more (the C++
# standard library only): pbls::Error, the seeded random numbers, atomic file
# writes, timing, the search path for the data files scenes name, the
# memory check of large allocations, the SIGINT flag, the tables that
# register each family of kinds, and the exclusive claims that share a
# sequence's frames among workers (threads for their heartbeat).
find_package(Threads REQUIRED)
add_library(pbls_base STATIC atomic_file.cpp claim.cpp data_path.cpp interrupt.cpp memory.cpp)
add_library(pbls::base ALIAS pbls_base)
target_include_directories(pbls_base PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pbls_base PUBLIC Threads::Threads PRIVATE pbls_options)
