# Test suite of renderer/cli (pbls_add_test_suite, see tests/CMakeLists.txt):
# the option parser and the PATH lookup in-process, and the help of every
# command and benchmark of the built program.
# nlohmann-json parses the benchmarks' output (test_bench_chapter7.cpp).
find_package(nlohmann_json 3 REQUIRED)
pbls_add_test_suite(test_cli
  test_args.cpp
  test_program_path.cpp
  test_help.cpp
  test_bench_chapter7.cpp
  test_bench_frame.cpp
)
target_link_libraries(test_cli PRIVATE pbls::cli nlohmann_json::nlohmann_json)
target_compile_definitions(test_cli PRIVATE PBLS_EXE="$<TARGET_FILE:pbls>")
add_dependencies(test_cli pbls)
