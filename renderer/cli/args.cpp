#include "render/cli/args.h"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <sstream>
#include <stdexcept>

namespace pbls::app {

namespace {

// Help text: names in a column this wide, lines at most this long.
constexpr size_t kColumn = 26;
constexpr size_t kWidth = 100;

std::string number_text(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

// Greedy word wrap; explicit newlines are kept.
std::string wrap(const std::string& text, size_t width) {
  std::string out;
  std::istringstream paragraphs(text);
  for (std::string para; std::getline(paragraphs, para);) {
    if (!out.empty()) out += '\n';
    std::istringstream words(para);
    size_t line = 0;
    for (std::string w; words >> w;) {
      if (line > 0 && line + 1 + w.size() > width) {
        out += '\n';
        line = 0;
      } else if (line > 0) {
        out += ' ';
        ++line;
      }
      out += w;
      line += w.size();
    }
  }
  return out;
}

// "a", "a or b", "a, b or c".
std::string either(const std::vector<std::string>& v) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i == 0 ? "" : i + 1 == v.size() ? " or " : ", ") + v[i];
  return s;
}

std::string join(const std::vector<std::string>& v, const std::string& sep) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? sep : "") + v[i];
  return s;
}

// Edit distance with adjacent transpositions (optimal string alignment), for
// "did you mean": a swapped pair of letters is one slip, not two.
size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::vector<size_t>> d(a.size() + 1, std::vector<size_t>(b.size() + 1));
  for (size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (size_t i = 1; i <= a.size(); ++i)
    for (size_t j = 1; j <= b.size(); ++j) {
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] != b[j - 1])});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[a.size()][b.size()];
}

// An argument CLI11 left over that reads as an option rather than a
// positional: "--x..." or "-x..." but not "--", "-" or a negative number.
bool looks_like_option(const std::string& a) {
  if (a.size() < 2 || a[0] != '-' || a == "--") return false;
  return a[1] == '-' || !std::isdigit(static_cast<unsigned char>(a[1]));
}

}  // namespace

struct Args::Impl {
  std::string command, about;
  CLI::App app;
  std::deque<OptionSpec> specs;  // declaration order; a deque keeps references stable
  std::string group = "options";
  std::vector<std::string> positional;

  Impl(std::string c, std::string a) : command(std::move(c)), about(std::move(a)) {
    // Positionals and unknown options are left over for parse() to report
    // in this project's words; a repeated option keeps its last value.
    app.allow_extras();
    app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast)->group(group);
    app.set_help_flag("-h,--help", "print this help and exit");
  }

  [[noreturn]] void fail(const std::string& message) const { throw Error(command + ": " + message); }

  const OptionSpec* find_key(const std::string& key) const {
    for (const OptionSpec& s : specs)
      if (s.key_ == key) return &s;
    return nullptr;
  }
  // The option an argument names: "--out", "--out=x", "-o", "-ox".
  const OptionSpec* find_word(const std::string& word) const {
    for (const OptionSpec& s : specs) {
      if (s.kind_ == OptionSpec::Kind::Positional) continue;
      if (word == s.long_name_ || word.rfind(s.long_name_ + "=", 0) == 0) return &s;
      if (!s.short_name_.empty() && word.rfind(s.short_name_, 0) == 0) return &s;
    }
    return nullptr;
  }
  // The declared option `key`, of kind `kind` when given: reading one
  // that is not declared, or as another type, is a programming error.
  const OptionSpec& option(const std::string& key, std::optional<OptionSpec::Kind> kind = std::nullopt) const {
    const OptionSpec* s = find_key(key);
    if (!s || s->kind_ == OptionSpec::Kind::Positional)
      throw std::logic_error(command + ": no option --" + key + " is declared");
    if (kind && s->kind_ != *kind) throw std::logic_error(command + ": --" + key + " is read as another type");
    return *s;
  }
  const OptionSpec& of(const CLI::Option* o) const {
    for (const OptionSpec& s : specs)
      if (s.cli_ == o) return s;
    throw std::logic_error(command + ": an option CLI11 knows and Args does not");
  }

  static bool takes_value(const OptionSpec& s) {
    return s.kind_ != OptionSpec::Kind::Positional && s.kind_ != OptionSpec::Kind::Flag;
  }
  // "--out DIR", "-o OUT.ply", "--quiet", "SCENE.json": as in the usage line.
  static std::string synopsis_word(const OptionSpec& s) {
    if (s.kind_ == OptionSpec::Kind::Positional) return s.long_name_;
    const std::string& name = s.short_name_.empty() ? s.long_name_ : s.short_name_;
    return takes_value(s) ? name + " " + s.value_name_ : name;
  }
  // "--out (-o)": as in the list of valid options.
  static std::string listed_name(const OptionSpec& s) {
    return s.short_name_.empty() ? s.long_name_ : s.long_name_ + " (" + s.short_name_ + ")";
  }

  std::string valid_options() const {
    std::vector<const OptionSpec*> v;
    for (const OptionSpec& s : specs)
      if (s.kind_ != OptionSpec::Kind::Positional) v.push_back(&s);
    std::sort(v.begin(), v.end(), [](const OptionSpec* a, const OptionSpec* b) { return a->key_ < b->key_; });
    std::vector<std::string> names;
    for (const OptionSpec* s : v) names.push_back(listed_name(*s));
    return join(names, ", ");
  }

  std::string usage() const {
    const std::string lead = "usage: " + command + " ";
    std::vector<std::string> words;
    std::vector<bool> done(specs.size(), false);
    for (size_t i = 0; i < specs.size(); ++i) {
      const OptionSpec& s = specs[i];
      if (done[i] || s.cli_ == app.get_help_ptr()) continue;
      done[i] = true;
      if (s.kind_ == OptionSpec::Kind::Positional || s.required_) {
        words.push_back(synopsis_word(s));
        continue;
      }
      // Two options that exclude each other share a bracket: [--a A | --b B].
      std::string w = "[" + synopsis_word(s);
      for (const std::string& other : s.excludes_)
        for (size_t j = i + 1; j < specs.size(); ++j)
          if (!done[j] && specs[j].key_ == other) {
            w += " | " + synopsis_word(specs[j]);
            done[j] = true;
          }
      words.push_back(w + "]");
    }
    std::string out = lead;
    size_t line = lead.size();
    for (size_t i = 0; i < words.size(); ++i) {
      if (i > 0 && line + 1 + words[i].size() > kWidth) {
        out += "\n" + std::string(lead.size(), ' ');
        line = lead.size();
      } else if (i > 0) {
        out += ' ';
        ++line;
      }
      out += words[i];
      line += words[i].size();
    }
    return out;
  }

  // A help entry: "-o, --out OUT.ply" in the name column, then the
  // description and, on a line of its own, the facts.
  static std::string entry_name(const OptionSpec& s) {
    const std::string names = s.short_name_.empty() ? s.long_name_ : s.short_name_ + ", " + s.long_name_;
    return takes_value(s) ? names + " " + s.value_name_ : names;
  }
  std::string entry_text(const OptionSpec& s) const {
    const std::string d = wrap(s.description_, kWidth - kColumn), f = wrap(facts(s), kWidth - kColumn);
    return d.empty() || f.empty() ? d + f : d + "\n" + f;
  }

  // The line under a description: default, valid values, relations.
  std::string facts(const OptionSpec& s) const {
    std::vector<std::string> f;
    using K = OptionSpec::Kind;
    if (s.kind_ == K::Positional || s.required_) {
      f.push_back("required");
    } else if (takes_value(s)) {
      if (!s.default_text_.empty()) f.push_back("default: " + s.default_text_);
      else if (s.default_value_) f.push_back("default: " + *s.default_value_);
    }
    if (s.kind_ == K::Integer) f.push_back("valid: " + std::to_string(s.int_lo_) + " to " + std::to_string(s.int_hi_));
    if (s.kind_ == K::Number) f.push_back("valid: " + number_text(s.num_lo_) + " to " + number_text(s.num_hi_));
    if (s.kind_ == K::Resolution) f.push_back("valid: W and H 1 to " + std::to_string(s.max_size_));
    if (!s.choices_.empty()) f.push_back("valid: " + join(s.choices_, ", "));
    for (const std::string& o : s.excludes_) f.push_back("not with --" + o);
    for (const std::string& o : s.needs_) f.push_back("needs --" + o);
    return join(f, "; ");
  }

  // Checks one value against its declaration; `text` is given or default.
  void check(const OptionSpec& s, const std::string& v) const {
    using K = OptionSpec::Kind;
    if (s.kind_ == K::Integer) {
      (void)to_integer(s, v);
    } else if (s.kind_ == K::Number) {
      (void)to_number(s, v);
    } else if (s.kind_ == K::Resolution) {
      (void)to_resolution(s, v);
    } else if (!s.choices_.empty() && std::find(s.choices_.begin(), s.choices_.end(), v) == s.choices_.end()) {
      fail(s.long_name_ + " must be " + either(s.choices_) + ", got '" + v + "'");
    }
  }
  long long to_integer(const OptionSpec& s, const std::string& v) const {
    errno = 0;
    char* end = nullptr;
    const long long x = std::strtoll(v.c_str(), &end, 10);
    if (v.empty() || *end != '\0' || errno == ERANGE || x < s.int_lo_ || x > s.int_hi_)
      fail(s.long_name_ + " must be an integer in [" + std::to_string(s.int_lo_) + ", " + std::to_string(s.int_hi_) +
           "], got '" + v + "'");
    return x;
  }
  double to_number(const OptionSpec& s, const std::string& v) const {
    errno = 0;
    char* end = nullptr;
    const double x = std::strtod(v.c_str(), &end);
    if (v.empty() || *end != '\0' || errno == ERANGE || !(x >= s.num_lo_ && x <= s.num_hi_))
      fail(s.long_name_ + " must be a number in [" + number_text(s.num_lo_) + ", " + number_text(s.num_hi_) +
           "], got '" + v + "'");
    return x;
  }
  Resolution to_resolution(const OptionSpec& s, const std::string& v) const {
    Resolution r;
    char tail = 0;
    if (std::sscanf(v.c_str(), "%dx%d%c", &r.width, &r.height, &tail) != 2 || r.width < 1 || r.height < 1 ||
        r.width > s.max_size_ || r.height > s.max_size_)
      fail(s.long_name_ + " must be WxH with both in [1, " + std::to_string(s.max_size_) + "], e.g. 640x480; got '" +
           v + "'");
    return r;
  }

  void reject_unknown() const {
    for (const std::string& a : app.remaining()) {
      if (!looks_like_option(a)) continue;
      const std::string name = a.substr(0, a.find('='));
      const std::string bare = name.substr(name.find_first_not_of('-'));
      std::string guess;
      size_t best = 3;
      for (const OptionSpec& s : specs) {
        if (s.kind_ == OptionSpec::Kind::Positional) continue;
        const size_t d = edit_distance(bare, s.key_);
        if (d < best && d < bare.size()) {
          best = d;
          guess = s.long_name_;
        }
      }
      fail("unknown option " + name + (guess.empty() ? "" : " (did you mean " + guess + "?)") +
           "; valid options: " + valid_options());
    }
  }

  std::string see_help() const { return "\n" + usage() + "\n(" + command + " --help describes every option)"; }
};

namespace {

// CLI11's help layout with this project's entries: the usage line, the
// command's paragraph, then per group every argument, its description
// (wrapped), and on the next line its default and valid values.
class HelpFormatter : public CLI::Formatter {
 public:
  explicit HelpFormatter(const Args::Impl& impl) : impl_(impl) {
    column_width(kColumn);
    label("Positionals", "arguments");
  }

  std::string make_help(const CLI::App* app, std::string, CLI::AppFormatMode mode) const override {
    std::string out = make_usage(app, "") + "\n" + wrap(impl_.about, kWidth) + "\n";
    const std::string positionals = make_positionals(app);
    if (!positionals.empty()) out += "\n" + positionals;
    return out + "\n" + make_groups(app, mode);
  }
  std::string make_usage(const CLI::App*, std::string) const override { return impl_.usage() + "\n"; }
  std::string make_group(std::string group, bool is_positional, std::vector<const CLI::Option*> opts) const override {
    std::string out = group + ":\n";
    for (const CLI::Option* o : opts) out += make_option(o, is_positional);
    return out;
  }
  std::string make_option_name(const CLI::Option* o, bool) const override { return impl_.entry_name(impl_.of(o)); }
  std::string make_option_opts(const CLI::Option*) const override { return ""; }
  std::string make_option_desc(const CLI::Option* o) const override { return impl_.entry_text(impl_.of(o)); }

 private:
  const Args::Impl& impl_;
};

}  // namespace

OptionSpec& OptionSpec::integer(long long lo, long long hi) {
  kind_ = Kind::Integer;
  int_lo_ = lo;
  int_hi_ = hi;
  return *this;
}

OptionSpec& OptionSpec::number(double lo, double hi) {
  kind_ = Kind::Number;
  num_lo_ = lo;
  num_hi_ = hi;
  return *this;
}

OptionSpec& OptionSpec::choices(std::vector<std::string> valid) {
  choices_ = std::move(valid);
  return *this;
}

OptionSpec& OptionSpec::resolution(int max) {
  kind_ = Kind::Resolution;
  max_size_ = max;
  return *this;
}

OptionSpec& OptionSpec::default_value(std::string text) {
  default_value_ = std::move(text);
  return *this;
}

OptionSpec& OptionSpec::default_value(double value) {
  char b[32];
  const auto r = std::to_chars(b, b + sizeof b, value);
  return default_value(std::string(b, r.ptr));
}

OptionSpec& OptionSpec::default_text(std::string text) {
  default_text_ = std::move(text);
  return *this;
}

OptionSpec& OptionSpec::required() {
  required_ = true;
  return *this;
}

OptionSpec& OptionSpec::excludes(std::string other) {
  excludes_.push_back(std::move(other));
  return *this;
}

OptionSpec& OptionSpec::needs(std::string other) {
  needs_.push_back(std::move(other));
  return *this;
}

Args::Args(std::string command, std::string about)
    : impl_(std::make_unique<Impl>(std::move(command), std::move(about))) {
  impl_->app.formatter(std::make_shared<HelpFormatter>(*impl_));
  OptionSpec& help = impl_->specs.emplace_back();
  help.kind_ = OptionSpec::Kind::Flag;
  help.key_ = "help";
  help.long_name_ = "--help";
  help.short_name_ = "-h";
  help.description_ = "print this help and exit";
  help.cli_ = impl_->app.get_help_ptr();
  help.cli_->group(impl_->group);
}

Args::~Args() = default;

void Args::group(std::string title) { impl_->group = std::move(title); }

OptionSpec& Args::add_positional(std::string name, std::string description) {
  OptionSpec& s = impl_->specs.emplace_back();
  s.kind_ = OptionSpec::Kind::Positional;
  s.key_ = s.long_name_ = s.value_name_ = name;
  s.description_ = std::move(description);
  // CLI11's own name for it only has to be a valid positional name.
  s.cli_ = impl_->app.add_option("argument" + std::to_string(impl_->specs.size()));
  return s;
}

namespace {

// "-o,--out" -> "-o" and "--out".
void split_names(const std::string& command, const std::string& names, std::string& short_name,
                 std::string& long_name) {
  std::stringstream ss(names);
  for (std::string n; std::getline(ss, n, ',');) {
    if (n.size() > 2 && n.rfind("--", 0) == 0 && long_name.empty()) long_name = n;
    else if (n.size() == 2 && n[0] == '-' && n[1] != '-' && short_name.empty()) short_name = n;
    else throw std::logic_error(command + ": bad option names '" + names + "'");
  }
  if (long_name.empty()) throw std::logic_error(command + ": option '" + names + "' has no long name");
}

}  // namespace

OptionSpec& Args::add_option(std::string names, std::string value_name, std::string description) {
  OptionSpec& s = impl_->specs.emplace_back();
  split_names(impl_->command, names, s.short_name_, s.long_name_);
  s.kind_ = OptionSpec::Kind::Text;
  s.key_ = s.long_name_.substr(2);
  s.value_name_ = std::move(value_name);
  s.description_ = std::move(description);
  s.cli_ = impl_->app.add_option(names)->group(impl_->group);
  return s;
}

OptionSpec& Args::add_flag(std::string names, std::string description) {
  OptionSpec& s = impl_->specs.emplace_back();
  split_names(impl_->command, names, s.short_name_, s.long_name_);
  s.kind_ = OptionSpec::Kind::Flag;
  s.key_ = s.long_name_.substr(2);
  s.description_ = std::move(description);
  s.cli_ = impl_->app.add_flag(names)->group(impl_->group);
  return s;
}

void Args::parse(int argc, char** argv) {
  Impl& m = *impl_;
  using K = OptionSpec::Kind;
  // The declarations themselves: wrong ones are the program's fault, found
  // by any run (the tests run --help of every command).
  for (const OptionSpec& s : m.specs) {
    if (s.description_.empty()) throw std::logic_error(m.command + ": " + s.long_name_ + " has no description");
    if (Impl::takes_value(s) && !s.required_ && !s.default_value_ && s.default_text_.empty())
      throw std::logic_error(m.command + ": " + s.long_name_ + " declares no default");
    if (s.default_value_) {
      try {
        m.check(s, *s.default_value_);
      } catch (const Error& e) {
        throw std::logic_error(std::string("the default of ") + e.what());
      }
    }
    for (const auto* list : {&s.excludes_, &s.needs_})
      for (const std::string& o : *list)
        if (!m.find_key(o)) throw std::logic_error(m.command + ": " + s.long_name_ + " refers to unknown --" + o);
  }

  std::vector<std::string> words;
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    // CLI11 2.1 reads "--name=" as "--name" alone and takes the next
    // argument as the value; an empty value is what was written, so it is
    // passed on as its own empty argument (and is then checked as one).
    const OptionSpec* s = a.size() > 3 && a.back() == '=' ? m.find_word(a) : nullptr;
    if (s && a == s->long_name_ + "=") {
      if (!Impl::takes_value(*s)) m.fail("option " + s->long_name_ + " takes no value");
      words.push_back(s->long_name_);
      words.push_back("");
    } else {
      words.push_back(a);
    }
  }

  try {
    // CLI11 takes the arguments last first.
    m.app.parse(std::vector<std::string>(words.rbegin(), words.rend()));
  } catch (const CLI::CallForHelp&) {
    throw HelpRequested(help());
  } catch (const CLI::ParseError& e) {
    if (m.app.get_help_ptr()->count() > 0) throw HelpRequested(help());
    m.reject_unknown();
    // CLI11 stops short of a value only when the arguments run out, so the
    // option that needed one is the last argument.
    if (dynamic_cast<const CLI::ArgumentMismatch*>(&e) && !words.empty())
      if (const OptionSpec* s = m.find_word(words.back()); s && Impl::takes_value(*s))
        m.fail("option " + s->long_name_ + " needs a value (" + s->value_name_ + ")");
    m.fail(e.what());
  }
  m.reject_unknown();

  size_t wanted = 0;
  for (const OptionSpec& s : m.specs) wanted += s.kind_ == K::Positional;
  for (const std::string& a : m.app.remaining()) {
    if (a == "--") continue;
    std::vector<std::string> names;
    for (const OptionSpec& s : m.specs)
      if (s.kind_ == K::Positional) names.push_back(s.long_name_);
    m.fail("unexpected argument '" + a + "'; " +
           (wanted ? "the arguments are " + join(names, " ") + " and options" : "it takes options only") +
           m.see_help());
  }
  m.positional.clear();
  for (const OptionSpec& s : m.specs) {
    if (s.kind_ != K::Positional) continue;
    if (s.cli_->count() == 0) m.fail("missing " + s.long_name_ + " (" + s.description_ + ")" + m.see_help());
    m.positional.push_back(s.cli_->results().back());
  }
  for (const OptionSpec& s : m.specs)
    if (s.required_ && s.cli_->count() == 0)
      m.fail("missing " + Impl::synopsis_word(s) + " (" + s.description_ + ")" + m.see_help());

  for (OptionSpec& s : m.specs) {
    s.given_.reset();
    if (s.kind_ == K::Positional || s.cli_->count() == 0) continue;
    if (s.kind_ == K::Flag) {
      // A flag written alone reads as "true"; anything else had "=value".
      for (const std::string& r : s.cli_->results())
        if (r != "true") m.fail("option " + s.long_name_ + " takes no value");
      continue;
    }
    const std::string v = s.cli_->results().back();
    m.check(s, v);
    s.given_ = v;
  }
  for (const OptionSpec& s : m.specs) {
    if (s.cli_->count() == 0 || s.kind_ == K::Positional) continue;
    for (const std::string& o : s.excludes_)
      if (m.find_key(o)->cli_->count() > 0) m.fail("give " + s.long_name_ + " or --" + o + ", not both");
    for (const std::string& o : s.needs_)
      if (const OptionSpec* n = m.find_key(o); n->cli_->count() == 0)
        m.fail(s.long_name_ + " needs " + Impl::synopsis_word(*n));
  }
}

std::string Args::usage() const { return impl_->usage(); }

std::string Args::help() const {
  std::string h = impl_->app.help();
  while (!h.empty() && std::isspace(static_cast<unsigned char>(h.back()))) h.pop_back();
  return h;
}

bool Args::flag(const std::string& name) const { return impl_->option(name, OptionSpec::Kind::Flag).cli_->count() > 0; }

std::optional<std::string> Args::get(const std::string& name) const { return impl_->option(name).given_; }

std::string Args::get_or(const std::string& name, const std::string& fallback) const {
  return get(name).value_or(fallback);
}

std::optional<long long> Args::get_int(const std::string& name) const {
  const OptionSpec& s = impl_->option(name, OptionSpec::Kind::Integer);
  if (!s.given_) return std::nullopt;
  return impl_->to_integer(s, *s.given_);
}

std::optional<double> Args::get_double(const std::string& name) const {
  const OptionSpec& s = impl_->option(name, OptionSpec::Kind::Number);
  if (!s.given_) return std::nullopt;
  return impl_->to_number(s, *s.given_);
}

std::optional<Resolution> Args::get_resolution(const std::string& name) const {
  const OptionSpec& s = impl_->option(name, OptionSpec::Kind::Resolution);
  if (!s.given_) return std::nullopt;
  return impl_->to_resolution(s, *s.given_);
}

std::string Args::value(const std::string& name) const {
  const OptionSpec& s = impl_->option(name);
  if (s.given_) return *s.given_;
  if (!s.default_value_) throw std::logic_error(impl_->command + ": --" + name + " has no default value");
  return *s.default_value_;
}

long long Args::integer(const std::string& name) const {
  return impl_->to_integer(impl_->option(name, OptionSpec::Kind::Integer), value(name));
}

double Args::number(const std::string& name) const {
  return impl_->to_number(impl_->option(name, OptionSpec::Kind::Number), value(name));
}

Resolution Args::resolution(const std::string& name) const {
  return impl_->to_resolution(impl_->option(name, OptionSpec::Kind::Resolution), value(name));
}

const std::vector<std::string>& Args::positional() const { return impl_->positional; }

const std::string& Args::command() const { return impl_->command; }

}  // namespace pbls::app
