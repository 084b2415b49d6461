#include "bench_process.h"

#include "pbls/base/error.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace pbls::app {

namespace fs = std::filesystem;

int run_logged(const std::vector<std::string>& argv, const fs::path& log, const std::string& who) {
  const pid_t pid = fork();
  if (pid < 0) throw Error(who + ": fork: " + std::string(std::strerror(errno)));
  if (pid == 0) {
    if (FILE* f = std::fopen(log.c_str(), "w")) {
      dup2(fileno(f), 1);
      dup2(fileno(f), 2);
    }
    std::vector<char*> a;
    for (const std::string& s : argv) a.push_back(const_cast<char*>(s.c_str()));
    a.push_back(nullptr);
    execv(a[0], a.data());
    std::fprintf(stderr, "%s: cannot run %s: %s\n", who.c_str(), a[0], std::strerror(errno));
    _exit(127);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

}  // namespace pbls::app
