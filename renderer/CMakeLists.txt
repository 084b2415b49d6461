find_package(nlohmann_json 3 REQUIRED)

# The command-line program: `pbls bench ...`, later `pbls render ...`.
add_executable(pbls
  app/main.cpp
  app/bench_core.cpp
  app/cli.cpp
)
target_link_libraries(pbls PRIVATE pbls::core nlohmann_json::nlohmann_json pbls_options)
