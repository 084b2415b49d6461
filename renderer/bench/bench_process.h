#pragma once
// Running other programs from a benchmark (pbls itself, Blender): the PATH
// lookup and a child whose output goes to a log file. Shared by bench frame
// (Cycles) and bench fluid-dam-break (Mantaflow).
#include <filesystem>
#include <string>
#include <vector>

namespace pbls::app {

// `name` if it holds a '/' (and is executable), else the first executable
// `name` on PATH; "" when there is none.
std::string find_on_path(const std::string& name);

// Runs argv (argv[0] a path) with its stdout and stderr to `log`; the exit
// code, or 128 + the signal. `who` prefixes the errors ("bench frame").
int run_logged(const std::vector<std::string>& argv, const std::filesystem::path& log, const std::string& who);

}  // namespace pbls::app
