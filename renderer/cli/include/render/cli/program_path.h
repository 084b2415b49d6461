/// @file program_path.h
/// @brief Finding another program to run (sbatch for `pbls farm`, Blender
/// for the benchmarks that compare with Cycles and Mantaflow).
#pragma once

#include <string>

namespace pbls::app {

/// `name` itself if it holds a '/' (a path, as execv takes it) and is
/// executable, else the first executable file `name` in the directories of
/// $PATH (an empty entry is the current directory, as for the shell);
/// "" when there is none. Directories named `name` are skipped.
std::string find_on_path(const std::string& name);

}  // namespace pbls::app
