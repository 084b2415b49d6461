// find_on_path (render/cli/program_path.h), which pbls farm (sbatch) and the
// benchmarks (Blender) share: a name with a slash is taken as a path, a
// bare name is looked up along $PATH in order, skipping entries that are
// not executable or are directories, and "" says there is none.
#include "render/cli/program_path.h"

#include <doctest/doctest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>

using namespace pbls::app;
namespace fs = std::filesystem;

namespace {

// A file at p with the given mode.
void make_file(const fs::path& p, mode_t mode) {
  std::ofstream(p) << "#!/bin/sh\n";
  REQUIRE(::chmod(p.c_str(), mode) == 0);
}

// Sets $PATH for its lifetime, then puts the old value back.
struct ScopedPath {
  std::optional<std::string> old;
  explicit ScopedPath(const std::string& value) {
    if (const char* p = std::getenv("PATH")) old = p;
    ::setenv("PATH", value.c_str(), 1);
  }
  ~ScopedPath() {
    if (old) ::setenv("PATH", old->c_str(), 1);
    else ::unsetenv("PATH");
  }
};

fs::path scratch() {
  const fs::path d = fs::temp_directory_path() / ("pbls_test_program_path." + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

}  // namespace

TEST_CASE("find_on_path: a bare name is the first executable file of that name along $PATH") {
  const fs::path d = scratch();
  for (const char* sub : {"a", "b", "c", "d"}) fs::create_directories(d / sub);
  make_file(d / "a" / "prog", 0644);        // not executable: skipped
  fs::create_directories(d / "b" / "prog");  // a directory (searchable, so X_OK passes): skipped
  make_file(d / "c" / "prog", 0755);        // the first that counts
  make_file(d / "d" / "prog", 0755);        // later on PATH: not chosen
  {
    const ScopedPath path((d / "a").string() + ":" + (d / "b").string() + ":" + (d / "c").string() + ":" +
                          (d / "d").string());
    CHECK(find_on_path("prog") == (d / "c" / "prog").string());
    // Not found anywhere on PATH.
    CHECK(find_on_path("no-such-program-pbls") == "");
  }
  {
    // Only the non-executable file and the directory: none.
    const ScopedPath path((d / "a").string() + ":" + (d / "b").string());
    CHECK(find_on_path("prog") == "");
  }
  fs::remove_all(d);
}

TEST_CASE("find_on_path: a name with a slash is a path, taken if executable, never looked up on $PATH") {
  const fs::path d = scratch();
  fs::create_directories(d / "bin");
  make_file(d / "bin" / "tool", 0755);
  make_file(d / "plain", 0644);
  const ScopedPath path((d / "bin").string());
  // Executable: returned as given.
  CHECK(find_on_path((d / "bin" / "tool").string()) == (d / "bin" / "tool").string());
  // Relative with a slash: as given, not joined to a PATH entry.
  const fs::path cwd = fs::current_path();
  fs::current_path(d);
  CHECK(find_on_path("./bin/tool") == "./bin/tool");
  // bin/tool exists under PATH's d/bin only as d/bin/tool, so "bin/tool"
  // searched along PATH would be d/bin/bin/tool (missing): found as a path.
  CHECK(find_on_path("bin/tool") == "bin/tool");
  fs::current_path(cwd);
  // Not executable, or missing: none, even though PATH holds a "tool".
  CHECK(find_on_path((d / "plain").string()) == "");
  CHECK(find_on_path((d / "missing" / "tool").string()) == "");
  fs::remove_all(d);
}
