/// @file atomic_file.h
/// @brief Replacing a file so that a reader sees either the old file or the
/// complete new one, never a truncated mix.
///
/// The content goes to a fresh temporary file in the target's directory (a
/// rename is atomic only within one file system, POSIX rename(2)); the
/// temporary is fsynced, renamed over the target, and the directory is
/// fsynced so the rename survives a crash. Point caches, OpenVDB grids,
/// meshes, EXR and PNG images all write this way.
#pragma once

#include <functional>
#include <string>

namespace pbls {

/// Calls `write(tmp_path)`, which must write the whole file at `tmp_path`,
/// then commits it under `path`. The temporary is named
/// `.<name>.pbls-tmp.<pid>.<n>` beside `path` and created exclusively
/// (O_EXCL) with mode 0666 minus the umask, as any new file. On any failure
/// (`write` throws, fsync or rename fails) the temporary is removed and
/// pbls::Error naming `path` is thrown; an existing file at `path` is then
/// left as it was. A symbolic link at `path` is replaced, not written
/// through.
void write_atomically(const std::string& path, const std::function<void(const std::string& tmp_path)>& write);

namespace detail {
/// Test seam: when set, called with the temporary's path after `write`
/// returned and before the fsync and rename, so a test can inspect the
/// temporary or force a late failure by throwing. Set it only while no write
/// runs; an empty function clears it.
void set_atomic_write_hook(std::function<void(const std::string& tmp_path)> hook);
}  // namespace detail

}  // namespace pbls
