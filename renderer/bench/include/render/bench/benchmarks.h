/// @file benchmarks.h
/// @brief The benchmarks behind `pbls bench NAME --json`. Each takes the
/// arguments after its name, prints one JSON object on stdout and returns the
/// exit code; bad options throw pbls::Error like every subcommand.
#pragma once

#include <span>

namespace pbls::app {

struct Benchmark {
  const char* name;
  const char* summary;
  int (*run)(int argc, char** argv);
};

/// Every benchmark, in the order `pbls --help` lists them.
std::span<const Benchmark> benchmarks();

}  // namespace pbls::app
