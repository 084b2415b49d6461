// The data search path (pbls/base/data_path.h): the order of the places a
// relative name is looked up in, the default data folder and its agreement
// with the build's fetch script, and what a scene file naming a missing
// file reports, in the library and from the program.
#include "render_test_util.h"

#include "pbls/base/data_path.h"
#include "pbls/base/error.h"

#include <doctest/doctest.h>

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

using namespace pbls;
using namespace pbls::render;
using namespace pbls::render::test;
namespace fs = std::filesystem;

namespace {

// Sets environment variables for one test and restores them after: the
// other test cases of this process read the real ones.
class EnvGuard {
 public:
  ~EnvGuard() {
    for (auto it = saved_.rbegin(); it != saved_.rend(); ++it) {
      if (it->second) ::setenv(it->first.c_str(), it->second->c_str(), 1);
      else ::unsetenv(it->first.c_str());
    }
  }
  void set(const char* name, const std::optional<std::string>& value) {
    const char* old = std::getenv(name);
    saved_.emplace_back(name, old ? std::optional<std::string>(old) : std::nullopt);
    if (value) ::setenv(name, value->c_str(), 1);
    else ::unsetenv(name);
  }

 private:
  std::vector<std::pair<std::string, std::optional<std::string>>> saved_;
};

void touch(const fs::path& p) {
  fs::create_directories(p.parent_path());
  write_text(p, "x");
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

TEST_CASE("data path: a relative name is found beside the scene, then in each PBLS_DATA_PATH folder in order, then in the default data folder") {
  const fs::path root = scratch_dir("data_path_order");
  const fs::path scene = root / "scene", p1 = root / "p1", p2 = root / "p2", xdg = root / "xdg";
  EnvGuard env;
  // An empty entry (the '::') is skipped, not taken as the working directory.
  env.set("PBLS_DATA_PATH", p1.string() + "::" + p2.string() + ":");
  env.set("XDG_DATA_HOME", xdg.string());
  std::vector<DataFolder> folders = data_search_path();
  REQUIRE(folders.size() == 3);
  CHECK(folders[0].path == p1);
  CHECK(folders[1].path == p2);
  CHECK(folders[2].path == xdg / "pbls");
  CHECK(folders[0].origin == "PBLS_DATA_PATH");
  CHECK(folders[2].origin == "the default data folder");
  folders.insert(folders.begin(), {scene, "the scene file's folder"});

  const std::string name = "meshes/a.off";
  CHECK(!find_data_file(name, folders));
  // A folder of that name is not the file.
  fs::create_directories(scene / name);
  CHECK(!find_data_file(name, folders));
  touch(xdg / "pbls" / name);
  CHECK(find_data_file(name, folders) == xdg / "pbls" / name);
  touch(p2 / name);
  CHECK(find_data_file(name, folders) == p2 / name);
  touch(p1 / name);
  CHECK(find_data_file(name, folders) == p1 / name);
  fs::remove_all(scene / name);
  touch(scene / name);
  CHECK(find_data_file(name, folders) == scene / name);
  // An absolute name is itself or nothing, wherever copies lie.
  CHECK(find_data_file((p2 / name).string(), folders) == p2 / name);
  CHECK(!find_data_file((root / "nowhere.off").string(), folders));
}

TEST_CASE("data path: the default data folder follows XDG_DATA_HOME when absolute, then HOME, as the fetch script does") {
  const fs::path out = scratch_dir("data_path_default") / "dir.txt";
  // The folder tests/mesh/fetch_cgal_meshes.cmake fills, under the same
  // environment: it must be <default data folder>/cgal, where the scenes
  // and benchmarks look for "cgal/...".
  auto fetch_script_dir = [&] {
    const std::string cmd = std::string("'") + PBLS_CMAKE_COMMAND + "' -DPRINT_DIR=ON -P '" + PBLS_SOURCE_DIR +
                            "/tests/mesh/fetch_cgal_meshes.cmake' > '" + out.string() + "'";
    const int status = std::system(cmd.c_str());
    REQUIRE(WIFEXITED(status));
    REQUIRE(WEXITSTATUS(status) == 0);
    std::string s = read_text(out);
    while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
    return s;
  };
  struct Case {
    std::optional<std::string> xdg, home;
    std::string expected;
  };
  const Case cases[] = {
      {"/var/data/someone", "/home/someone", "/var/data/someone/pbls"},
      // The XDG Base Directory Specification: a relative value is ignored.
      {"relative/data", "/home/someone", "/home/someone/.local/share/pbls"},
      {"", "/home/someone", "/home/someone/.local/share/pbls"},
      {std::nullopt, "/home/someone", "/home/someone/.local/share/pbls"},
      {std::nullopt, std::nullopt, ""},
  };
  for (const Case& c : cases) {
    INFO("XDG_DATA_HOME=", c.xdg.value_or("(unset)"), " HOME=", c.home.value_or("(unset)"));
    EnvGuard env;
    env.set("XDG_DATA_HOME", c.xdg);
    env.set("HOME", c.home);
    env.set("PBLS_DATA_PATH", std::nullopt);
    CHECK(default_data_dir() == fs::path(c.expected));
    CHECK(fetch_script_dir() == (c.expected.empty() ? "" : c.expected + "/cgal"));
    const auto folders = data_search_path();
    CHECK(folders.size() == (c.expected.empty() ? 0u : 1u));
    if (c.expected.empty())
      CHECK(data_file_not_found("x.off", folders).find("no default data folder") != std::string::npos);
  }
}

TEST_CASE("data path: a scene finds a file on PBLS_DATA_PATH, and a missing one is an error at its key listing every place looked in") {
  const fs::path root = scratch_dir("data_path_scene");
  const fs::path data = root / "data", xdg = root / "xdg", scenes = root / "scenes";
  fs::create_directories(data / "shapes");
  fs::create_directories(scenes);
  fs::copy_file(fs::path(PBLS_SOURCE_DIR) / "tests" / "render" / "scenes" / "icosphere.off", data / "shapes" / "ico.off");
  EnvGuard env;
  env.set("PBLS_DATA_PATH", data.string());
  env.set("XDG_DATA_HOME", xdg.string());
  auto scene = [&](const std::string& file) {
    return R"({"camera": {"type": "pinhole", "eye": [0, 0, 3], "target": [0, 0, 0]},
  "materials": {"grey": {"type": "diffuse"}},
  "shapes": [
    {"type": "mesh", "file": ")" + file + R"(", "material": "grey"}]})";
  };
  write_text(scenes / "found.json", scene("shapes/ico.off"));
  write_text(scenes / "missing.json", scene("shapes/nope.off"));

  SceneOverrides over;
  over.width = 8;
  over.height = 8;
  const RenderJob job = load_scene((scenes / "found.json").string(), over);
  CHECK(job.scene->stats().triangles > 0);

  const std::vector<std::string> places = {(scenes / "shapes" / "nope.off").string() + " (the scene file's folder)",
                                           (data / "shapes" / "nope.off").string() + " (PBLS_DATA_PATH)",
                                           (xdg / "pbls" / "shapes" / "nope.off").string() +
                                               " (the default data folder)"};
  std::string message;
  try {
    load_scene((scenes / "missing.json").string(), over);
  } catch (const Error& e) {
    message = e.what();
  }
  INFO(message);
  CHECK(message.find("missing.json:4:30: /shapes/0/file: no such file: 'shapes/nope.off'; looked for ") !=
        std::string::npos);
  for (const std::string& p : places) CHECK(message.find(p) != std::string::npos);

  // The program says the same on stderr, exits 1 and writes nothing.
  const std::string pbls = (fs::path(PBLS_BINARY_DIR) / "renderer" / "pbls").string();
  const fs::path target = root / "out", err = root / "stderr.txt";
  const std::string cmd = "'" + pbls + "' render '" + (scenes / "missing.json").string() + "' --out '" +
                          target.string() + "' --quiet 2> '" + err.string() + "'";
  const int status = std::system(cmd.c_str());
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 1);
  CHECK(!fs::exists(target));
  const std::string text = read_text(err);
  INFO(text);
  for (const std::string& p : places) CHECK(text.find(p) != std::string::npos);
}
