// libFuzzer target: the PLY point-cache reader (pbls/io/ply.h), both
// dimensions, with the header comments. Read from memory through the
// reader's stream entry point (the file entry point only opens the file and
// calls it), so no execution touches the file system.
#include "pbls/base/error.h"
#include "pbls/io/ply.h"

#include <cstdint>
#include <sstream>
#include <string>

namespace {

template <int D>
void read(const std::string& bytes, pbls::PlyInfo* info) {
  std::istringstream in(bytes, std::ios::binary);
  try {
    pbls::read_ply<D>(in, "fuzz.ply", info);
  } catch (const pbls::Error&) {
    // The reader's way of refusing a bad file; any other exception escapes
    // and libFuzzer reports it (fuzz_util.h).
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  pbls::PlyInfo info;
  read<3>(bytes, &info);
  read<2>(bytes, nullptr);
  return 0;
}
