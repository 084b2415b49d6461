// libFuzzer target: the mesh loader (pbls/mesh/mesh.h): assimp's readers
// and our glue (the weld, the checks), then repair_mesh (repair.h), as
// `pbls convert` loads a mesh. The first input byte picks the format,
// since assimp dispatches on the extension: 0 OBJ, 1 PLY, 2 OFF, 3 STL;
// the rest is the file, read from memory (load_mesh_from_memory: assimp's
// in-memory stream, the same readers). Through a scratch file assimp's PLY
// reader spent 40% of the time in read and lseek calls.
#include "pbls/base/error.h"
#include "pbls/mesh/mesh.h"

#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  static const char* const kNames[] = {"fuzz.obj", "fuzz.ply", "fuzz.off", "fuzz.stl"};
  try {
    pbls::MeshReport report;
    pbls::load_mesh_from_memory(data + 1, size - 1, kNames[data[0] % 4], &report);
  } catch (const pbls::Error&) {
    // The loader's way of refusing a bad file; any other exception escapes
    // and libFuzzer reports it (fuzz_util.h).
  }
  return 0;
}
