/// @file atomic_file.h
/// @brief Write a file under a temporary name, then rename it into place, so
/// that readers never see a partial file under the final name.
#pragma once

#include <functional>
#include <string>

namespace pbls {

/// Calls write(temp_path), then renames temp_path to path. If write throws
/// or the rename fails, the temporary is removed and pbls::Error (or the
/// original exception) propagates; nothing appears under `path`.
void write_atomically(const std::string& path, const std::function<void(const std::string&)>& write);

}  // namespace pbls
