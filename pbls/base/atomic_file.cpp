#include "pbls/base/atomic_file.h"

#include "pbls/base/error.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <set>
#include <system_error>

namespace pbls {

namespace {

std::function<void(const std::string&)>& hook() {
  static std::function<void(const std::string&)> h;
  return h;
}

std::string errno_message(int e) { return std::error_code(e, std::generic_category()).message(); }

// Removes the temporary unless released; keeps every exit path (exceptions
// from the writer included) from leaving it behind.
class TempGuard {
 public:
  explicit TempGuard(std::string path) : path_(std::move(path)) {}
  TempGuard(const TempGuard&) = delete;
  TempGuard& operator=(const TempGuard&) = delete;
  ~TempGuard() {
    if (!path_.empty()) ::unlink(path_.c_str());
  }
  void release() { path_.clear(); }

 private:
  std::string path_;
};

// The directory a temporary for `path` goes in (beside it); pbls::Error when
// `path` names no file.
std::filesystem::path directory_of(const std::string& path) {
  const std::filesystem::path target(path);
  const std::string name = target.filename().string();
  if (name.empty() || name == "." || name == "..") throw Error("cannot write '" + path + "': not a file name");
  return target.has_parent_path() ? target.parent_path() : std::filesystem::path(".");
}

// Makes the renames in `dir` durable. Some file systems refuse fsync on a
// directory (EINVAL); the complete files are already in place, so that is
// not an error.
void sync_directory(const std::filesystem::path& dir) {
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

// This host's name as it goes into temporaries' names: without '.' (the
// name's fields are dot-separated) or '/'.
const std::string& host_name() {
  static const std::string host = [] {
    char buf[256] = {};
    std::string h = ::gethostname(buf, sizeof buf - 1) == 0 && buf[0] ? std::string(buf) : std::string("localhost");
    for (char& c : h)
      if (c == '.' || c == '/') c = '_';
    return h;
  }();
  return host;
}

void rename_over(const std::string& tmp, const std::string& path) {
  if (::rename(tmp.c_str(), path.c_str()) != 0)
    throw Error("cannot write '" + path + "': cannot rename the temporary over it: " + errno_message(errno));
}

}  // namespace

// Removes, once per directory and process, the temporaries in `dir` that a
// process of this host left when it died before renaming them (see
// write_atomically in atomic_file.h). Such a name can never be renamed by
// anyone: its writer is gone, and a new process with that pid makes names
// with its own counter, which a stale file only makes it skip (O_EXCL).
void remove_stale_temporaries(const std::filesystem::path& dir) {
  static std::mutex mutex;
  static std::set<std::string> swept;
  std::error_code ec;
  const std::filesystem::path key = std::filesystem::absolute(dir, ec);
  {
    std::lock_guard lock(mutex);
    if (!swept.insert(key.string()).second) return;
  }
  const std::string mark = ".pbls-tmp." + host_name() + ".";
  std::vector<std::filesystem::path> stale;
  for (std::filesystem::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string f = it->path().filename().string();
    const size_t at = f.rfind(mark);
    if (f.empty() || f[0] != '.' || at == std::string::npos) continue;
    // "<pid>.<n>" after the mark, both decimal.
    const std::string rest = f.substr(at + mark.size());
    const size_t dot = rest.find('.');
    if (dot == 0 || dot == std::string::npos || dot + 1 == rest.size() ||
        rest.find_first_not_of("0123456789.") != std::string::npos || rest.find('.', dot + 1) != std::string::npos)
      continue;
    const long pid = std::strtol(rest.substr(0, dot).c_str(), nullptr, 10);
    if (pid <= 0 || pid == long(::getpid())) continue;
    if (::kill(pid_t(pid), 0) != 0 && errno == ESRCH) stale.push_back(it->path());
  }
  for (const auto& p : stale) ::unlink(p.c_str());
}


std::string temporary_mark(long pid) { return ".pbls-tmp." + host_name() + "." + std::to_string(pid) + "."; }

void detail::set_atomic_write_hook(std::function<void(const std::string&)> h) { hook() = std::move(h); }

void write_atomically(const std::string& path, const std::function<void(const std::string&)>& write,
                      AtomicBatch* batch) {
  const std::filesystem::path dir = directory_of(path);
  const std::string name = std::filesystem::path(path).filename().string();

  // Reserve a name no other writer (thread or process) can share: pid plus a
  // process-wide counter, created with O_EXCL; retry if a stale file of a
  // crashed process with a recycled pid holds it.
  static std::atomic<unsigned long> counter{0};
  remove_stale_temporaries(dir);
  const std::string mark = temporary_mark(long(::getpid()));
  std::string tmp;
  for (int attempt = 0;; ++attempt) {
    tmp = (dir / ("." + name + mark + std::to_string(counter++))).string();
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0) {
      ::close(fd);
      break;
    }
    const int e = errno;
    if (e != EEXIST || attempt >= 100)
      throw Error("cannot write '" + path + "': cannot create a temporary file in '" + dir.string() +
                  "': " + errno_message(e));
  }
  TempGuard guard(tmp);

  try {
    write(tmp);
    if (const auto& h = hook()) h(tmp);
  } catch (const std::exception& e) {
    throw Error("cannot write '" + path + "': " + e.what());
  }

  // fsync through a fresh descriptor: the writer (OpenImageIO) has closed its
  // own, and fsync flushes the file's pages whichever descriptor asks.
  const int fd = ::open(tmp.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw Error("cannot write '" + path + "': cannot reopen the temporary: " + errno_message(errno));
  if (::fsync(fd) != 0) {
    const int e = errno;
    ::close(fd);
    throw Error("cannot write '" + path + "': fsync failed: " + errno_message(e));
  }
  ::close(fd);

  if (batch) {
    // Staged before the guard lets go: if the push throws, the guard still
    // removes the temporary.
    batch->staged_.push_back({tmp, path});
    guard.release();
    return;
  }
  rename_over(tmp, path);
  guard.release();
  sync_directory(dir);
}

AtomicBatch::~AtomicBatch() {
  for (const Staged& s : staged_) ::unlink(s.tmp.c_str());
}

void AtomicBatch::commit() {
  for (const Staged& s : staged_) {
    struct stat st {};
    if (::lstat(s.path.c_str(), &st) == 0 && S_ISDIR(st.st_mode))
      throw Error("cannot write '" + s.path + "': cannot rename the temporary over it: " + errno_message(EISDIR));
  }
  // Renamed files leave the batch one by one, so that a failed rename
  // leaves the destructor only the temporaries still to be removed; the
  // directories of those already renamed are synced either way.
  std::vector<std::filesystem::path> dirs;
  auto sync_all = [&] {
    for (const auto& d : dirs) sync_directory(d);
  };
  try {
    while (!staged_.empty()) {
      const Staged& s = staged_.front();
      rename_over(s.tmp, s.path);
      const std::filesystem::path dir = directory_of(s.path);
      if (std::find(dirs.begin(), dirs.end(), dir) == dirs.end()) dirs.push_back(dir);
      staged_.erase(staged_.begin());
    }
  } catch (...) {
    sync_all();
    throw;
  }
  sync_all();
}

}  // namespace pbls
