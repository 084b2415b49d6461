#include "render/cli/args.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdlib>

namespace pbls::app {

namespace {
std::string join_options(const std::vector<std::string>& a, const std::vector<std::string>& b) {
  std::vector<std::string> all = a;
  all.insert(all.end(), b.begin(), b.end());
  std::sort(all.begin(), all.end());
  std::string s;
  for (const auto& n : all) s += (s.empty() ? "--" : ", --") + n;
  return s.empty() ? "(none)" : s;
}
}  // namespace

Args::Args(std::string command, int argc, char** argv, const std::vector<std::string>& value_options,
           const std::vector<std::string>& flags)
    : command_(std::move(command)) {
  auto has = [](const std::vector<std::string>& v, const std::string& s) {
    return std::find(v.begin(), v.end(), s) != v.end();
  };
  for (int i = 0; i < argc; ++i) {
    const std::string a0 = argv[i];
    // A command with its own help flag prints its own page.
    if (has(flags, "help") || has(flags, "h") || has(value_options, "h")) break;
    if (a0 == "--help" || a0 == "-h")
      throw HelpRequested(command_ + ": options " + join_options(value_options, flags) +
                          " (pbls --help lists the commands)");
  }
  for (int i = 0; i < argc; ++i) {
    std::string a = argv[i];
    // One-letter options may also be written with one dash: -o OUT.
    const bool short_opt = a.size() == 2 && a[0] == '-' && a[1] != '-' && !std::isdigit(static_cast<unsigned char>(a[1]));
    if ((a.size() > 2 && a.rfind("--", 0) == 0) || short_opt) {
      std::string name = a.substr(short_opt ? 1 : 2), value;
      bool inline_value = false;
      if (auto eq = name.find('='); eq != std::string::npos) {
        value = name.substr(eq + 1);
        name = name.substr(0, eq);
        inline_value = true;
      }
      if (has(flags, name)) {
        if (inline_value) throw Error(command_ + ": option --" + name + " takes no value");
        flags_set_.push_back(name);
      } else if (has(value_options, name)) {
        if (!inline_value) {
          if (i + 1 >= argc) throw Error(command_ + ": option --" + name + " needs a value");
          value = argv[++i];
        }
        values_[name] = value;
      } else if (name == "h" && has(flags, "help")) {
        flags_set_.push_back("help");
      } else {
        throw Error(command_ + ": unknown option --" + name + "; valid options: " + join_options(value_options, flags));
      }
    } else {
      positional_.push_back(a);
    }
  }
}

bool Args::flag(const std::string& name) const {
  return std::find(flags_set_.begin(), flags_set_.end(), name) != flags_set_.end();
}

std::optional<std::string> Args::get(const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end()) return std::nullopt;
  return it->second;
}

std::string Args::get_or(const std::string& name, const std::string& def) const { return get(name).value_or(def); }

std::optional<long long> Args::get_int(const std::string& name, long long lo, long long hi) const {
  auto v = get(name);
  if (!v) return std::nullopt;
  errno = 0;
  char* end = nullptr;
  const long long x = std::strtoll(v->c_str(), &end, 10);
  if (v->empty() || *end != '\0' || errno == ERANGE || x < lo || x > hi)
    throw Error(command_ + ": --" + name + " must be an integer in [" + std::to_string(lo) + ", " +
                std::to_string(hi) + "], got '" + *v + "'");
  return x;
}

std::optional<double> Args::get_double(const std::string& name, double lo, double hi) const {
  auto v = get(name);
  if (!v) return std::nullopt;
  errno = 0;
  char* end = nullptr;
  const double x = std::strtod(v->c_str(), &end);
  if (v->empty() || *end != '\0' || errno == ERANGE || !(x >= lo && x <= hi))
    throw Error(command_ + ": --" + name + " must be a number in [" + std::to_string(lo) + ", " +
                std::to_string(hi) + "], got '" + *v + "'");
  return x;
}

}  // namespace pbls::app
