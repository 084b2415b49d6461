/// @file data_path.h
/// @brief Where the data files that scene files and benchmarks name (meshes,
/// .vdb grids, .ply point caches, environment maps) are looked up.
///
/// An absolute name is used as it is. A relative name is looked up in order
///   1. in the folder of the scene file that names it (the scene reader
///      puts it first; a benchmark has none),
///   2. in each folder of `$PBLS_DATA_PATH`, colon-separated as PATH (empty
///      entries are skipped; relative ones are relative to the working
///      directory),
///   3. in the default data folder, `$XDG_DATA_HOME/pbls`, or
///      `$HOME/.local/share/pbls` when XDG_DATA_HOME is unset, empty or not
///      absolute (the XDG Base Directory Specification ignores a relative
///      value),
/// and the first regular file found wins. The default folder depends on the
/// user, not on any build: the build of the tests and .ci/fetch-meshes put
/// CGAL's meshes in its `cgal/` subfolder, so `"mesh": "cgal/armadillo.off"`
/// works from any build tree. tests/mesh/fetch_cgal_meshes.cmake computes
/// the same default folder and must follow these rules.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace pbls {

/// One folder of the search path and why it is there, for error messages
/// ("the scene file's folder", "PBLS_DATA_PATH", "the default data folder").
struct DataFolder {
  std::filesystem::path path;
  std::string origin;
};

/// The default data folder from the environment; empty when neither
/// XDG_DATA_HOME (absolute) nor HOME is set.
std::filesystem::path default_data_dir();

/// The folders of `$PBLS_DATA_PATH`, then the default data folder (if any).
/// A reader of a file that names other files puts that file's folder first.
std::vector<DataFolder> data_search_path();

/// The file `name` names: itself when absolute, else the first regular
/// file `folder / name` over `folders` in order. Nothing when not found.
std::optional<std::filesystem::path> find_data_file(const std::string& name, const std::vector<DataFolder>& folders);

/// The message for a `name` that find_data_file did not find: every path
/// tried, in order, with its origin, and how to add a folder.
std::string data_file_not_found(const std::string& name, const std::vector<DataFolder>& folders);

}  // namespace pbls
