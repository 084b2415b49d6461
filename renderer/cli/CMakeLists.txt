# pbls::cli: the option parser every subcommand and benchmark uses, and the
# errors that choose the program's exit code.
add_library(pbls_cli STATIC args.cpp)
add_library(pbls::cli ALIAS pbls_cli)
target_include_directories(pbls_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pbls_cli PUBLIC pbls::base PRIVATE pbls_options)
