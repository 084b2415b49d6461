# pbls::cli: the command-line layer every subcommand and benchmark uses
# (declared options read with CLI11, checked values, help pages), the
# errors that choose the program's exit code, and the PATH lookup of the
# programs they run (program_path.h). CLI11 stays private: commands
# see only render/cli/args.h.
find_package(CLI11 2 CONFIG REQUIRED)
add_library(pbls_cli STATIC args.cpp program_path.cpp)
add_library(pbls::cli ALIAS pbls_cli)
target_include_directories(pbls_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pbls_cli PUBLIC pbls::base PRIVATE CLI11::CLI11 pbls_options)
