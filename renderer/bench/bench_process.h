#pragma once
// Running other programs from a benchmark (pbls itself, Blender): a child
// whose output goes to a log file, and the PATH lookup (render/cli/
// program_path.h, shared with pbls farm). Shared by bench frame (Cycles) and
// bench fluid-dam-break (Mantaflow).
#include "render/cli/program_path.h"

#include <filesystem>
#include <string>
#include <vector>

namespace pbls::app {

// Runs argv (argv[0] a path) with its stdout and stderr to `log`; the exit
// code, or 128 + the signal. `who` prefixes the errors ("bench frame").
int run_logged(const std::vector<std::string>& argv, const std::filesystem::path& log, const std::string& who);

}  // namespace pbls::app
