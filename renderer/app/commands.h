/// @file commands.h
/// @brief The subcommands of the `pbls` program. Each takes the arguments
/// after its own name and returns the process exit code; errors are thrown
/// as pbls::Error and printed by main.
#pragma once

namespace pbls::app {

int bench_core(int argc, char** argv);
int bench_enright(int argc, char** argv);
int bench_zalesak(int argc, char** argv);
int bench_vortex(int argc, char** argv);
int bench_march(int argc, char** argv);

}  // namespace pbls::app
