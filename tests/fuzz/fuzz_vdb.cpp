// libFuzzer target: the .vdb importer (pbls/io/vdb.h). OpenVDB itself is
// Debian's, not instrumented; what is fuzzed is our glue: the exceptions
// OpenVDB throws on a bad file must come out as pbls::Error naming the
// file, and a grid it accepts must be checked (class, type, transform)
// before its voxels are read.
#include "fuzz_util.h"

#include "pbls/io/vdb.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return fuzz::run(data, size, ".vdb", [](const std::string& path) {
    pbls::VdbGridInfo info;
    pbls::read_vdb_level_set(path, "", &info);
  });
}
