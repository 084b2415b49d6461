// The built program's help: `pbls --help` lists the commands and the
// benchmarks, and `pbls COMMAND --help` documents every option COMMAND
// accepts (the list its unknown-option error gives) with a description
// and, for an option with a value, a default or "required".
#include <doctest/doctest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

struct Run {
  int code = -1;
  std::string out, err;
};

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

Run run_pbls(const std::string& args) {
  static int n = 0;
  const fs::path dir = fs::path(PBLS_BINARY_DIR) / "test_tmp" /
                       ("cli-" + std::to_string(::getpid()) + "-" + std::to_string(n++));
  fs::create_directories(dir);
  const std::string cmd = std::string("'") + PBLS_EXE + "' " + args + " >'" + (dir / "out").string() + "' 2>'" +
                          (dir / "err").string() + "'";
  const int status = std::system(cmd.c_str());
  REQUIRE(WIFEXITED(status));
  Run r{WEXITSTATUS(status), slurp(dir / "out"), slurp(dir / "err")};
  fs::remove_all(dir);
  return r;
}

std::vector<std::string> lines(const std::string& s) {
  std::vector<std::string> v;
  std::istringstream in(s);
  for (std::string l; std::getline(in, l);) v.push_back(l);
  return v;
}

std::vector<std::string> words(const std::string& s) {
  std::vector<std::string> v;
  std::string w;
  for (char c : s + " ") {
    if (c == ' ' || c == ',') {
      if (!w.empty()) v.push_back(w);
      w.clear();
    } else {
      w += c;
    }
  }
  return v;
}

// The names listed under `heading` in `pbls --help` ("  render     ...").
std::vector<std::string> listed(const std::string& help, const std::string& heading) {
  std::vector<std::string> names;
  bool in = false;
  for (const std::string& l : lines(help)) {
    if (l.rfind(heading, 0) == 0) {
      in = true;
    } else if (in && l.rfind("  ", 0) == 0) {
      names.push_back(words(l)[0]);
    } else if (in) {
      break;
    }
  }
  return names;
}

// One entry of a command's help: "  -o, --out DIR     description" and the
// lines indented under it.
struct Entry {
  std::vector<std::string> names;  // "-o", "--out", "DIR"
  std::string first;               // the text on the entry's first line after the names (or the next line)
  std::string text;                // all of its text
};

std::vector<Entry> entries(const std::string& help) {
  std::vector<Entry> v;
  bool open = false;
  for (const std::string& l : lines(help)) {
    const size_t indent = l.find_first_not_of(' ');
    if (indent == std::string::npos || indent == 0) {
      open = false;
    } else if (indent == 2) {
      const size_t gap = l.find("  ", 2);
      Entry e;
      e.names = words(l.substr(2, gap == std::string::npos ? std::string::npos : gap - 2));
      if (gap != std::string::npos) e.first = l.substr(l.find_first_not_of(' ', gap));
      e.text = e.first;
      v.push_back(e);
      open = true;
    } else if (open) {
      Entry& e = v.back();
      const std::string t = l.substr(indent);
      if (e.first.empty()) e.first = t;
      e.text += "\n" + t;
    }
  }
  return v;
}

bool starts_with_fact(const std::string& s) {
  for (const char* f : {"default:", "required", "valid:", "not with", "needs"})
    if (s.rfind(f, 0) == 0) return true;
  return false;
}

// The long names in "...; valid options: --a, --b (-b), --c".
std::vector<std::string> valid_options(const std::string& err) {
  const std::string key = "valid options: ";
  const size_t at = err.find(key);
  REQUIRE_MESSAGE(at != std::string::npos, err);
  std::vector<std::string> v;
  for (const std::string& w : words(err.substr(at + key.size(), err.find('\n', at) - at - key.size())))
    if (w.rfind("--", 0) == 0) v.push_back(w);
  return v;
}

// `pbls COMMAND --help` exits 0 with its page on stdout, and that page
// documents every option COMMAND accepts.
void check_help(const std::string& command, int usage_exit_code) {
  INFO("pbls " << command);
  const Run h = run_pbls(command + " --help");
  CHECK(h.code == 0);
  CHECK(h.err.empty());
  CHECK(h.out.rfind("usage: pbls " + command, 0) == 0);
  const std::vector<Entry> es = entries(h.out);
  const Run bad = run_pbls(command + " --no-such-option");
  CHECK(bad.code == usage_exit_code);
  CHECK(bad.out.empty());
  const std::vector<std::string> options = valid_options(bad.err);
  CHECK(options.size() >= 2);
  for (const std::string& o : options) {
    INFO(o << "\n" << h.out);
    const auto e = std::find_if(es.begin(), es.end(), [&](const Entry& x) {
      return std::find(x.names.begin(), x.names.end(), o) != x.names.end();
    });
    REQUIRE(e != es.end());
    CHECK(!e->first.empty());
    CHECK_FALSE(starts_with_fact(e->first));
    // A word after the names that is not an option name is the value's.
    const bool takes_value =
        std::any_of(e->names.begin(), e->names.end(), [](const std::string& w) { return w[0] != '-'; });
    if (takes_value) {
      const size_t d = e->text.find("default: ");
      const bool has_default = d != std::string::npos && d + 9 < e->text.size() && e->text[d + 9] != ' ' &&
                               e->text[d + 9] != ';' && e->text[d + 9] != '\n';
      CHECK((has_default || e->text.find("\nrequired") != std::string::npos));
    }
  }
  // Positionals: described, and required.
  for (const Entry& e : es)
    if (e.names.size() == 1 && e.names[0][0] != '-') {
      INFO(e.names[0]);
      CHECK(!e.first.empty());
      CHECK_FALSE(starts_with_fact(e.first));
      CHECK(e.text.find("\nrequired") != std::string::npos);
    }
}

const std::string& program_help() {
  static const Run r = run_pbls("--help");
  return r.out;
}

}  // namespace

TEST_CASE("help: pbls --help lists the commands and the benchmarks on stdout and exits 0") {
  const Run r = run_pbls("--help");
  CHECK(r.code == 0);
  CHECK(r.err.empty());
  CHECK(r.out.rfind("usage: pbls COMMAND", 0) == 0);
  const std::vector<std::string> commands = listed(r.out, "commands:"), benches = listed(r.out, "benchmarks");
  for (const char* c : {"render", "bench", "import", "export", "diff", "convert"})
    CHECK_MESSAGE(std::find(commands.begin(), commands.end(), c) != commands.end(), c);
  for (const char* b : {"core", "convert", "render", "enright", "zalesak", "vortex", "march", "poisson", "chapter7-wcsph",
                        "chapter7-filter", "vs-openvdb"})
    CHECK_MESSAGE(std::find(benches.begin(), benches.end(), b) != benches.end(), b);
  const Run b = run_pbls("bench --help");
  CHECK(b.code == 0);
  CHECK(b.out == r.out);
  // Without a command: the same list, as an error.
  const Run none = run_pbls("");
  CHECK(none.code == 2);
  CHECK(none.err == r.out);
}

TEST_CASE("help: every command documents each option it accepts, with a description and a default") {
  const std::vector<std::string> commands = listed(program_help(), "commands:");
  REQUIRE(commands.size() >= 5);
  for (const std::string& c : commands)
    // pbls farm is a family of actions, each with its own options.
    if (c == "farm")
      for (const char* action : {"submit", "status", "plan"}) check_help(c + " " + action, 1);
    else if (c != "bench")
      check_help(c, c == "diff" ? 2 : 1);
}

TEST_CASE("help: every benchmark documents each option it accepts, with a description and a default") {
  const std::vector<std::string> benches = listed(program_help(), "benchmarks");
  REQUIRE(benches.size() >= 9);
  for (const std::string& b : benches) check_help("bench " + b, 1);
}
