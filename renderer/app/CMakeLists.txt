# pbls: the program. main.cpp dispatches to one file per subcommand; the
# benchmarks come from pbls::bench.
add_executable(pbls
  main.cpp
  convert.cpp
  diff.cpp
  interchange.cpp
  render.cpp
)
target_link_libraries(pbls PRIVATE pbls::cli pbls::bench pbls::core pbls::mesh pbls::io pbls::render
                      pbls::imaging nlohmann_json::nlohmann_json TBB::tbb pbls_options)
