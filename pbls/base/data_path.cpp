#include "pbls/base/data_path.h"

#include <cstdlib>
#include <string_view>

namespace pbls {

namespace fs = std::filesystem;

fs::path default_data_dir() {
  if (const char* x = std::getenv("XDG_DATA_HOME"); x && *x && fs::path(x).is_absolute()) return fs::path(x) / "pbls";
  if (const char* h = std::getenv("HOME"); h && *h) return fs::path(h) / ".local" / "share" / "pbls";
  return {};
}

std::vector<DataFolder> data_search_path() {
  std::vector<DataFolder> out;
  if (const char* env = std::getenv("PBLS_DATA_PATH")) {
    std::string_view rest(env);
    while (true) {
      const size_t colon = rest.find(':');
      const std::string_view entry = rest.substr(0, colon);
      if (!entry.empty()) out.push_back({fs::path(entry), "PBLS_DATA_PATH"});
      if (colon == std::string_view::npos) break;
      rest.remove_prefix(colon + 1);
    }
  }
  if (fs::path d = default_data_dir(); !d.empty()) out.push_back({std::move(d), "the default data folder"});
  return out;
}

namespace {

bool is_file(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

// A tried path as the user should read it: absolute, without "." steps.
std::string shown(const fs::path& p) {
  std::error_code ec;
  const fs::path a = fs::absolute(p, ec);
  return (ec ? p : a).lexically_normal().string();
}

}  // namespace

std::optional<fs::path> find_data_file(const std::string& name, const std::vector<DataFolder>& folders) {
  const fs::path p(name);
  if (p.is_absolute()) {
    if (is_file(p)) return p;
    return std::nullopt;
  }
  for (const DataFolder& f : folders)
    if (fs::path c = f.path / p; is_file(c)) return c;
  return std::nullopt;
}

std::string data_file_not_found(const std::string& name, const std::vector<DataFolder>& folders) {
  const fs::path p(name);
  if (p.is_absolute()) return "no such file: " + name;
  std::string m = "no such file: '" + name + "'; looked for";
  for (size_t i = 0; i < folders.size(); ++i)
    m += (i ? ", " : " ") + shown(folders[i].path / p) + " (" + folders[i].origin + ")";
  if (folders.empty()) m += " nothing: no folder to look in";
  const fs::path home = default_data_dir();
  if (home.empty()) m += "; there is no default data folder: neither XDG_DATA_HOME nor HOME is set";
  m += "; PBLS_DATA_PATH (folders separated by ':') adds places to look";
  // The shipped scenes name CGAL's meshes so; say where they come from.
  if (name.rfind("cgal/", 0) == 0 && !home.empty())
    m += "; .ci/fetch-meshes (or a build of the tests) puts CGAL's meshes in " + (home / "cgal").string();
  return m;
}

}  // namespace pbls
