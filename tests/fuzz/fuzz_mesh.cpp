// libFuzzer target: the mesh loader (pbls/mesh/mesh.h): assimp's readers
// and our glue (the weld, the checks), then repair_mesh (repair.h), as
// `pbls convert` loads a mesh. The first input byte picks the format,
// since assimp dispatches on the extension: 0 OBJ, 1 PLY, 2 OFF, 3 STL;
// the rest is the file.
#include "fuzz_util.h"

#include "pbls/mesh/mesh.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  static const char* const kExtensions[] = {".obj", ".ply", ".off", ".stl"};
  const std::string extension = kExtensions[data[0] % 4];
  // One scratch file per extension (scratch_path keeps the first it is given).
  const std::string path = fuzz::scratch_path(".mesh") + extension;
  if (!fuzz::write_input(path, data + 1, size - 1)) std::abort();
  try {
    pbls::MeshReport report;
    pbls::load_mesh(path, &report);
  } catch (const pbls::Error&) {
  }
  return 0;
}
