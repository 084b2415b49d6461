// libFuzzer target: the PLY point-cache reader (pbls/io/ply.h), both
// dimensions, with the header comments.
#include "fuzz_util.h"

#include "pbls/io/ply.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  fuzz::run(data, size, ".ply", [](const std::string& path) {
    pbls::PlyInfo info;
    pbls::read_ply<3>(path, &info);
  });
  return fuzz::run(data, size, ".ply", [](const std::string& path) { pbls::read_ply<2>(path); });
}
