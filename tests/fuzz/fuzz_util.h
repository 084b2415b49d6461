// Shared by fuzz_scene and fuzz_vdb, whose readers take a path (a scene
// resolves the files it names against its own folder; OpenVDB's io::File
// reads the grids' metadata before their trees, which its stream reader
// cannot), so each input is written to one scratch file per process (in
// $TMPDIR, else /tmp) with the extension the reader dispatches on, and read
// back. fuzz_ply and fuzz_mesh read from memory.
#pragma once

#include "pbls/base/error.h"

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace fuzz {

/// The scratch file of this process, ending in `extension` (".json").
inline const std::string& scratch_path(const std::string& extension) {
  static const std::string path = [&] {
    const char* dir = std::getenv("TMPDIR");
    return std::string(dir && *dir ? dir : "/tmp") + "/pbls-fuzz-" + std::to_string(getpid()) + extension;
  }();
  return path;
}

/// Writes the input to the scratch file; false if that failed.
/// The old file is unlinked first, not truncated: ext4 (auto_da_alloc)
/// flushes a file truncated and rewritten to the disk when it is closed,
/// which made every execution wait for the disk (fuzz_ply: 120 executions
/// a second instead of 1500 on this project's machine).
inline bool write_input(const std::string& path, const uint8_t* data, size_t size) {
  ::unlink(path.c_str());
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return false;
  const bool ok = std::fwrite(data, 1, size, f) == size;
  return std::fclose(f) == 0 && ok;
}

/// Runs `read` on the input. A pbls::Error is the reader's way of refusing
/// a bad file and is the expected outcome for most inputs; any other
/// exception escapes, and libFuzzer reports it as a crash (an uncaught
/// std::bad_alloc, std::out_of_range, a JSON library error is a bug: the
/// reader must turn it into a located pbls::Error).
template <class Read>
int run(const uint8_t* data, size_t size, const std::string& extension, Read read) {
  const std::string& path = scratch_path(extension);
  if (!write_input(path, data, size)) std::abort();
  try {
    read(path);
  } catch (const pbls::Error&) {
  }
  return 0;
}

}  // namespace fuzz
