// libFuzzer target: the scene-file reader (render/tracing/scene_file.h),
// read and validated without building (no level-set fits, meshes or maps,
// and no rough plastic's E(mu) table, which was 84% of the time), as `pbls
// render` validates a file before anything else. Nothing is allocated by
// the size a file asks for: the film, point budgets and grids are checked
// against the memory as estimates only. Paths that a fuzzed scene names
// are resolved relative to the scratch file's folder.
#include "fuzz_util.h"

#include "render/tracing/scene_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return fuzz::run(data, size, ".json", [](const std::string& path) {
    pbls::render::LoadOptions options;
    options.build = false;
    pbls::render::load_scene(path, {}, options);
  });
}
