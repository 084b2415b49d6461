// The mesh that `pbls bench convert` and `pbls bench vs-openvdb` use when
// no --mesh is given.
#pragma once

#include "pbls/base/data_path.h"

#include <cstdio>
#include <string>

namespace pbls::app {

/// CGAL's armadillo, "cgal/armadillo.off" on the data search path (where
/// the test build and .ci/fetch-meshes put it), or "" when it is not found;
/// then stderr says where it was looked for and that `instead` (the
/// generated mesh the benchmark falls back to) is measured, and the
/// benchmark's JSON names that mesh.
inline std::string bench_armadillo(const char* bench, const char* instead) {
  const auto folders = data_search_path();
  if (const auto p = find_data_file("cgal/armadillo.off", folders)) return p->string();
  std::fprintf(stderr, "%s: %s.\n%s: measuring %s instead.\n", bench,
               data_file_not_found("cgal/armadillo.off", folders).c_str(), bench, instead);
  return "";
}

}  // namespace pbls::app
