/// @file claim.h
/// @brief Exclusive claims on units of work (a sequence's frames) shared by
/// any number of processes on any number of hosts through one directory.
///
/// The claims on `key` are the files `<dir>/<key>/<g>`, g = 0, 1, 2, ...
/// their generations, each created with open(O_CREAT | O_EXCL): of all the
/// processes that try to create the same generation, exactly one succeeds.
/// Only the highest generation counts. It is either a claim, holding the
/// claimant's host name, process id, start time (Unix seconds) and Slurm
/// job (SLURM_ARRAY_JOB_ID_TASK or SLURM_JOB_ID) when there is one, or a
/// release ("released done" or "released abandoned", then who): the key is
/// free. While a claim is held, a thread refreshes the file's mtime every
/// timeout / 4 (the heartbeat).
///
/// A claim is stale when its process is gone (same host name, kill(pid, 0)
/// fails with ESRCH) or its mtime is older than the timeout (another host
/// gone quiet, or a hung process). Claiming a free key or taking over a
/// stale claim is the same one atomic step: creating the generation above
/// the highest one seen. Processes that looked at the same state race for
/// the same generation and all but one lose; a process that looked at an
/// older state races for a generation that already exists and loses.
/// Nothing is ever deleted or renamed, so there is no window in which a
/// file a process judged can be swapped for another (no ABA): the
/// generations only grow, and they stay as the key's history (who claimed,
/// who was interrupted, who released). Whoever wins a claim must still
/// check that the work is not done (a release came between its look and
/// its claim), which is the caller's business.
///
/// On NFS: O_EXCL is atomic on NFSv3 and v4 servers (NFSv2 clients emulate
/// it, racily); utimensat(UTIME_NOW) is sent as "set to server time", but
/// the age is judged against the reader's clock, so the timeout must exceed
/// the hosts' clock skew (README, "Rendering on a cluster"). Host names must
/// be unique across the hosts that share the folder, and processes with one
/// host name must share one pid namespace (containers with their own pid
/// namespace need their own host names), or a live claim looks dead.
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
  bool released = false;  ///< the file is a release marker
  /// "host:pid (job J)".
  std::string text() const;
};

/// This process: host name, pid, now, the Slurm job from the environment.
ClaimHolder this_process();

/// What a directory says about one key.
struct ClaimState {
  bool claimed = false;    ///< the highest generation is a claim (not a release)
  int generation = -1;     ///< the highest one; -1: never claimed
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

  /// The state of `key` (never throws for a missing directory). Also the
  /// state of a released key: claimed = false, generation >= 0.
  ClaimState state(const std::string& key) const;
  /// Claims `key` if it is free or its claim is stale; nullptr when another
  /// process holds it (then `state`, if given, says who). pbls::Error
  /// naming the directory when it cannot be created or written.
  std::unique_ptr<Claim> try_claim(const std::string& key, ClaimState* state = nullptr) const;
  /// Every key with a generation, sorted.
  std::vector<std::string> keys() const;

 private:
  std::filesystem::path dir_;
  double timeout_;
};

/// A held claim: heartbeats until release() or destruction. Destroyed
/// unreleased (an exception while working) it writes an "abandoned"
/// release, so the next claimant starts at once and the history shows the
/// attempt.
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
  /// Stops the heartbeat and writes the "done" release.
  void release();

 private:
  friend class ClaimDirectory;
  Claim(std::filesystem::path dir, std::string key, int generation, std::string path, double timeout,
        ClaimState replaced);
  struct Heartbeat;
  void stop_heartbeat();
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
