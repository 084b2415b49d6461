# pbls::testing: accuracy measures of level sets against analytic shapes
# (convergence studies), for the test suites and the benchmarks. No shipped
# library links it.
add_library(pbls_testing STATIC accuracy.cpp)
add_library(pbls::testing ALIAS pbls_testing)
target_include_directories(pbls_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pbls_testing PUBLIC pbls::core PRIVATE pbls_options)
