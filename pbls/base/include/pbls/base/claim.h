/// @file claim.h
/// @brief Exclusive claims on units of work (a sequence's frames) shared by
/// any number of processes on any number of hosts through one directory.
///
/// A claim on `key` is a file `<dir>/<key>.claim.<g>`, g = 0, 1, 2, ... its
/// generation, created with open(O_CREAT | O_EXCL): of all the processes
/// that try to create the same generation, exactly one succeeds. The file
/// holds the claimant's host name, process id, start time (Unix seconds),
/// and the Slurm job (SLURM_JOB_ID / SLURM_ARRAY_JOB_ID_TASK) when there is
/// one. While the claim is held, a thread refreshes the file's mtime every
/// timeout / 4 (the heartbeat).
///
/// The holder of `key` is the process that created its highest
/// generation. A claim is stale when its process is gone (same host,
/// kill(pid, 0) fails with ESRCH) or its mtime is older than the timeout
/// (another host, or a hung process). A stale generation g is taken over by
/// creating generation g + 1, again with O_EXCL, so the takeover is one
/// atomic step: two processes that both judge g stale race for g + 1 and
/// one loses. Nothing is deleted or renamed during a takeover, hence no
/// process can remove a claim it did not judge. The winner then checks
/// that no generation above its own exists (a process that judged an older
/// generation stale and created one after the release removed it loses
/// that way); it must also check that the work is not already done (the
/// release came after it), which is the caller's business.
///
/// release() removes every generation of the key; the caller commits the
/// work's outputs before that. Generations below the holder's stay until
/// then as the key's history (who was interrupted).
///
/// On NFS: O_EXCL is atomic on NFSv3 and v4 servers (NFSv2 clients emulate
/// it, racily); mtimes set by the heartbeat come from the server's clock
/// (utimensat with UTIME_NOW is sent as "set to server time"), but the age
/// is judged against the reader's clock, so the timeout must exceed the
/// hosts' clock skew (README, "Rendering on a cluster").
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace pbls {

/// Who holds (or held) a claim, as its file says.
struct ClaimHolder {
  std::string host;
  long pid = 0;
  long long start = 0;  ///< Unix seconds when the claim was made
  std::string job;      ///< Slurm job ("1234" or "1234_5"); empty outside Slurm
  /// "host:pid (job J)".
  std::string text() const;
};

/// This process: host name, pid, now, the Slurm job from the environment.
ClaimHolder this_process();

/// What a directory says about one key.
struct ClaimState {
  bool claimed = false;    ///< some generation exists
  int generation = -1;     ///< the highest one
  ClaimHolder holder;      ///< its content (fields empty while it is being written)
  double age_seconds = 0;  ///< now - its mtime (the last heartbeat)
  bool stale = false;
  std::string why_stale;   ///< "process 123 on h is gone", "no heartbeat for 75 s"
};

class Claim;

/// The claims of one directory (created on the first claim).
class ClaimDirectory {
 public:
  /// `timeout_seconds` > 0: a claim whose mtime is older is stale.
  ClaimDirectory(std::filesystem::path dir, double timeout_seconds);

  const std::filesystem::path& dir() const { return dir_; }
  double timeout() const { return timeout_; }

  /// The state of `key` (never throws for a missing directory).
  ClaimState state(const std::string& key) const;
  /// Claims `key` if it is free or its claim is stale; nullptr when another
  /// process holds it (then `state`, if given, says who). pbls::Error
  /// naming the directory when it cannot be created or written.
  std::unique_ptr<Claim> try_claim(const std::string& key, ClaimState* state = nullptr) const;
  /// Every key with a claim file, sorted.
  std::vector<std::string> keys() const;

 private:
  std::filesystem::path dir_;
  double timeout_;
};

/// A held claim: heartbeats until release() or destruction. Destroyed
/// unreleased (an exception while working) it stops the heartbeat and
/// removes its own generation only, so the next claimant takes over at
/// once and the history shows the attempt.
class Claim {
 public:
  ~Claim();
  Claim(const Claim&) = delete;
  Claim& operator=(const Claim&) = delete;

  int generation() const { return generation_; }
  /// The state of the generation this claim replaced (claimed = false if
  /// the key was free).
  const ClaimState& replaced() const { return replaced_; }
  const std::string& path() const { return path_; }
  /// Stops the heartbeat and removes every generation of the key.
  void release();

 private:
  friend class ClaimDirectory;
  Claim(std::filesystem::path dir, std::string key, int generation, std::string path, double timeout,
        ClaimState replaced);
  struct Heartbeat;
  std::filesystem::path dir_;
  std::string key_;
  int generation_;
  std::string path_;
  ClaimState replaced_;
  std::unique_ptr<Heartbeat> heartbeat_;
  bool released_ = false;
};

namespace detail {
/// Test seam: called in try_claim after the stale judgement and before the
/// O_EXCL create of the next generation, so a test can hold processes
/// there and make them race. Empty: none.
void set_claim_race_hook(void (*hook)());
}  // namespace detail

}  // namespace pbls
