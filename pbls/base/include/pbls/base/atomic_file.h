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

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace pbls {

class AtomicBatch;

/// Calls `write(tmp_path)`, which must write the whole file at `tmp_path`,
/// then commits it under `path`. The temporary is named
/// `.<name>.pbls-tmp.<host>.<pid>.<n>` (temporary_mark()) beside `path` and
/// created exclusively (O_EXCL) with mode 0666 minus the umask, as any new
/// file. A process killed outright (SIGKILL, the OOM killer, a power cut)
/// leaves its temporary behind; the first write of a process into a
/// directory removes every such stale temporary there, those whose host is
/// this one and whose process is gone (kill(pid, 0) fails with ESRCH), so
/// that reruns into one output folder do not accumulate them. A temporary
/// of another host or of a live process is never touched. On any failure
/// (`write` throws, fsync or rename fails) the temporary is removed and
/// pbls::Error naming `path` is thrown; an existing file at `path` is then
/// left as it was. A symbolic link at `path` is replaced, not written
/// through.
///
/// With a `batch`, the complete and fsynced temporary is staged in it
/// instead of renamed: the file appears at batch->commit(), together with
/// the batch's other files.
void write_atomically(const std::string& path, const std::function<void(const std::string& tmp_path)>& write,
                      AtomicBatch* batch = nullptr);

/// Removes, once per directory and process, the stale temporaries in `dir`
/// (those of this host whose process is gone, as write_atomically's first
/// write there does). For a run that may write nothing into its output
/// folder (a sequence whose frames are all done), so that it still clears
/// what killed runs left.
void remove_stale_temporaries(const std::filesystem::path& dir);

/// ".pbls-tmp.<host>.<pid>.": the part of a temporary's name that says who
/// writes it (this host's name, '.' and '/' replaced by '_').
std::string temporary_mark(long pid);

/// Files that appear together or not at all: a render's EXR and PNG. Each
/// write_atomically(..., &batch) leaves its temporary staged; commit()
/// renames them over their targets in the order they were written, so a
/// reader that waits for the last one (a sequence waits for a frame's PNG)
/// finds the others complete. Until commit() every target holds its old
/// content, and a batch destroyed uncommitted (an error in a later write)
/// removes its temporaries: a failure anywhere before the commit changes
/// nothing.
///
/// commit() first checks that no target is a directory, the one way a
/// rename of a file over a name in the temporary's own directory fails in
/// practice (the temporary could be created there, so the directory is
/// writable); on that error nothing has been renamed. A rename that fails
/// anyway (a directory made at a target between the check and the rename)
/// throws pbls::Error naming its target after the earlier ones have been
/// committed. Not thread-safe: one batch is filled from one thread.
class AtomicBatch {
 public:
  AtomicBatch() = default;
  ~AtomicBatch();
  AtomicBatch(const AtomicBatch&) = delete;
  AtomicBatch& operator=(const AtomicBatch&) = delete;

  /// Renames every staged temporary over its target, in order, then
  /// fsyncs their directories. Committing an empty batch does nothing.
  void commit();

 private:
  friend void write_atomically(const std::string&, const std::function<void(const std::string&)>&, AtomicBatch*);
  struct Staged {
    std::string tmp, path;
  };
  std::vector<Staged> staged_;
};

namespace detail {
/// Test seam: when set, called with the temporary's path after `write`
/// returned and before the fsync and rename, so a test can inspect the
/// temporary or force a late failure by throwing. Set it only while no write
/// runs; an empty function clears it.
void set_atomic_write_hook(std::function<void(const std::string& tmp_path)> hook);
}  // namespace detail

}  // namespace pbls
