# pbls: the program. main.cpp dispatches to one file per subcommand; the
# benchmarks come from pbls::bench.
add_executable(pbls
  main.cpp
  convert.cpp
  diff.cpp
  farm.cpp
  interchange.cpp
  render.cpp
)
target_link_libraries(pbls PRIVATE pbls::cli pbls::bench pbls::core pbls::mesh pbls::io pbls::render
                      pbls::imaging nlohmann_json::nlohmann_json TBB::tbb pbls_options)
# The program sits at <build>/renderer/pbls, where the README and the tests
# that run it expect it.
set_target_properties(pbls PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/renderer)
