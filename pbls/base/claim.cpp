// Exclusive claims through O_EXCL files with generations (claim.h).
#include "pbls/base/claim.h"

#include "pbls/base/error.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>

namespace pbls {

namespace fs = std::filesystem;

namespace {

std::atomic<void (*)()> g_race_hook{nullptr};

std::string host_name() {
  char b[256] = {};
  if (gethostname(b, sizeof b - 1) != 0) return "unknown";
  return b;
}

// The generation a file name stands for, or -1.
int generation_of(const std::string& file) {
  if (file.empty() || file.size() > 9 ||
      !std::all_of(file.begin(), file.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return -1;
  return std::atoi(file.c_str());
}

std::vector<int> generations(const fs::path& dir, const std::string& key) {
  std::vector<int> g;
  std::error_code ec;
  for (fs::directory_iterator it(dir / key, ec), end; !ec && it != end; it.increment(ec)) {
    const int n = generation_of(it->path().filename().string());
    if (n >= 0) g.push_back(n);
  }
  std::sort(g.begin(), g.end());
  return g;
}

fs::path claim_path(const fs::path& dir, const std::string& key, int g) { return dir / key / std::to_string(g); }

ClaimHolder parse_holder(const std::string& text) {
  ClaimHolder h;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    const size_t sp = line.find(' ');
    if (sp == std::string::npos) continue;
    const std::string k = line.substr(0, sp), v = line.substr(sp + 1);
    if (k == "host") h.host = v;
    else if (k == "pid") h.pid = std::atol(v.c_str());
    else if (k == "start") h.start = std::atoll(v.c_str());
    else if (k == "job") h.job = v;
    else if (k == "released") h.released = true;
  }
  return h;
}

double now_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

}  // namespace

namespace detail {
void set_claim_race_hook(void (*hook)()) { g_race_hook = hook; }
}  // namespace detail

std::string ClaimHolder::text() const {
  std::string s = (host.empty() ? "?" : host) + ":" + std::to_string(pid);
  if (!job.empty()) s += " (job " + job + ")";
  return s;
}

ClaimHolder this_process() {
  ClaimHolder h;
  h.host = host_name();
  h.pid = long(getpid());
  h.start = (long long)std::time(nullptr);
  const char* array = std::getenv("SLURM_ARRAY_JOB_ID");
  const char* task = std::getenv("SLURM_ARRAY_TASK_ID");
  const char* job = std::getenv("SLURM_JOB_ID");
  if (array && task && *array && *task) h.job = std::string(array) + "_" + task;
  else if (job && *job) h.job = job;
  return h;
}

ClaimDirectory::ClaimDirectory(fs::path dir, double timeout_seconds) : dir_(std::move(dir)), timeout_(timeout_seconds) {
  if (!(timeout_seconds > 0.0)) throw Error("claim timeout must be positive");
}

ClaimState ClaimDirectory::state(const std::string& key) const {
  ClaimState s;
  const std::vector<int> g = generations(dir_, key);
  if (g.empty()) return s;
  s.claimed = true;
  s.generation = g.back();
  const fs::path p = claim_path(dir_, key, s.generation);
  struct stat st {};
  if (stat(p.c_str(), &st) != 0) {
    // Generations are never removed while a worker runs; only a user
    // clearing the folder gets here.
    return ClaimState{};
  }
  {
    std::ifstream f(p);
    std::stringstream ss;
    ss << f.rdbuf();
    s.holder = parse_holder(ss.str());
  }
  if (s.holder.released) {
    // The highest generation is a release: free, and the next claim is
    // the generation above it.
    s.claimed = false;
    return s;
  }
  s.age_seconds = std::max(0.0, now_seconds() - (double(st.st_mtim.tv_sec) + 1e-9 * double(st.st_mtim.tv_nsec)));
  // A process on this host that no longer exists: stale at once. EPERM
  // means it exists under another user.
  if (!s.holder.host.empty() && s.holder.pid > 0 && s.holder.host == host_name() &&
      kill(pid_t(s.holder.pid), 0) != 0 && errno == ESRCH) {
    s.stale = true;
    s.why_stale = "process " + std::to_string(s.holder.pid) + " on " + s.holder.host + " is gone";
  } else if (s.age_seconds > timeout_) {
    // Also covers a file left empty by a claimant that died between its
    // create and its write.
    char b[64];
    std::snprintf(b, sizeof b, "no heartbeat for %.0f s (timeout %.0f s)", s.age_seconds, timeout_);
    s.stale = true;
    s.why_stale = b;
  }
  return s;
}

std::vector<std::string> ClaimDirectory::keys() const {
  std::vector<std::string> k;
  std::error_code ec;
  for (fs::directory_iterator it(dir_, ec), end; !ec && it != end; it.increment(ec))
    if (it->is_directory(ec)) k.push_back(it->path().filename().string());
  std::sort(k.begin(), k.end());
  return k;
}

std::unique_ptr<Claim> ClaimDirectory::try_claim(const std::string& key, ClaimState* out_state) const {
  std::error_code ec;
  fs::create_directories(dir_ / key, ec);
  if (ec) throw Error("cannot create the claim directory " + (dir_ / key).string() + ": " + ec.message());
  const ClaimState s = state(key);
  if (out_state) *out_state = s;
  if (s.claimed && !s.stale) return nullptr;
  const int g = s.generation + 1;  // 0 for a key never claimed
  if (auto hook = g_race_hook.load()) hook();
  const fs::path p = claim_path(dir_, key, g);
  const int fd = open(p.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) {
    if (errno == EEXIST) {
      // Another process made this generation first (a takeover race, or a
      // free key claimed since the look).
      if (out_state) *out_state = state(key);
      return nullptr;
    }
    throw Error("cannot create the claim " + p.string() + ": " + std::strerror(errno));
  }
  const ClaimHolder me = this_process();
  const std::string text = "host " + me.host + "\npid " + std::to_string(me.pid) + "\nstart " +
                           std::to_string(me.start) + "\njob " + me.job + "\n";
  const bool ok = write(fd, text.data(), text.size()) == ssize_t(text.size()) && fsync(fd) == 0;
  const int err = errno;
  close(fd);
  if (!ok) {
    unlink(p.c_str());
    throw Error("cannot write the claim " + p.string() + ": " + std::strerror(err));
  }
  return std::unique_ptr<Claim>(new Claim(dir_, key, g, p.string(), timeout_, s));
}

// ---------------------------------------------------------------------------

struct Claim::Heartbeat {
  std::mutex mutex;
  std::condition_variable cv;
  bool stop = false;
  std::thread thread;
};

Claim::Claim(fs::path dir, std::string key, int generation, std::string path, double timeout, ClaimState replaced)
    : dir_(std::move(dir)), key_(std::move(key)), generation_(generation), path_(std::move(path)),
      replaced_(std::move(replaced)), heartbeat_(std::make_unique<Heartbeat>()) {
  // Four beats per timeout: a claim survives three lost or late ones.
  const auto period = std::chrono::duration<double>(timeout / 4.0);
  Heartbeat* hb = heartbeat_.get();
  const std::string p = path_;
  hb->thread = std::thread([hb, p, period] {
    std::unique_lock<std::mutex> lock(hb->mutex);
    while (!hb->cv.wait_for(lock, period, [hb] { return hb->stop; })) utimensat(AT_FDCWD, p.c_str(), nullptr, 0);
  });
}

namespace {

// Generation g + 1 saying that g's holder let go; a claimant that judged g
// stale and made g + 1 first has taken over, and then there is nothing to do.
void write_release(const fs::path& dir, const std::string& key, int g, const char* how) {
  const fs::path p = claim_path(dir, key, g + 1);
  const int fd = open(p.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) return;
  const ClaimHolder me = this_process();
  const std::string text = "released " + std::string(how) + "\nhost " + me.host + "\npid " +
                           std::to_string(me.pid) + "\nstart " + std::to_string(me.start) + "\n";
  const bool ok = write(fd, text.data(), text.size()) == ssize_t(text.size());
  fsync(fd);
  close(fd);
  // A marker without its "released" line would read as a fresh claim.
  if (!ok) unlink(p.c_str());
}

}  // namespace

void Claim::stop_heartbeat() {
  if (!heartbeat_ || !heartbeat_->thread.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(heartbeat_->mutex);
    heartbeat_->stop = true;
  }
  heartbeat_->cv.notify_all();
  heartbeat_->thread.join();
}

Claim::~Claim() {
  stop_heartbeat();
  if (!released_) write_release(dir_, key_, generation_, "abandoned");
}

void Claim::release() {
  if (released_) return;
  stop_heartbeat();
  write_release(dir_, key_, generation_, "done");
  released_ = true;
}

}  // namespace pbls
