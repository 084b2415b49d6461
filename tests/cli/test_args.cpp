// pbls::cli's Args in-process: the forms of arguments it reads, the value
// checks, and the messages of every kind of bad command line.
#include "render/cli/args.h"

#include <doctest/doctest.h>

#include <initializer_list>
#include <stdexcept>
#include <string>
#include <vector>

using namespace pbls;
using namespace pbls::app;

namespace {

// A command shaped like the real ones: a positional, options of each kind,
// flags, a short form, a pair that excludes each other and one that needs
// another.
void declare(Args& a) {
  a.add_positional("SCENE.json", "the scene file");
  a.add_option("-o,--out", "DIR", "output folder").default_value("out");
  a.add_option("--spp", "N", "samples per pixel").integer(1, 1 << 24).default_text("the scene's");
  a.add_option("--seed", "N", "seed").integer(0, 100).default_value(7);
  a.add_option("--alpha", "A", "false-failure rate").number(1e-12, 0.5).default_value(0.01);
  a.add_option("--sign", "METHOD", "sign method").choices({"winding", "pseudonormal"}).default_value("winding");
  a.add_option("--resolution", "WxH", "image size").resolution(4096).default_value("640x480");
  a.add_option("--cache-dir", "DIR", "cache folder").default_text("none").excludes("no-cache");
  a.add_flag("--no-cache", "no cache");
  a.add_option("--from-json", "FILE", "saved result").default_text("none").needs("out");
  a.add_flag("--quiet", "no summary");
}

void parse(Args& a, std::initializer_list<const char*> words) {
  std::vector<std::string> w(words.begin(), words.end());
  std::vector<char*> argv;
  for (std::string& s : w) argv.push_back(s.data());
  a.parse(int(argv.size()), argv.data());
}

// The message of the pbls::Error that parsing `words` throws.
std::string error_of(std::initializer_list<const char*> words) {
  Args a("pbls test", "A test command.");
  declare(a);
  try {
    parse(a, words);
  } catch (const HelpRequested&) {
    FAIL("help instead of an error");
  } catch (const Error& e) {
    return e.what();
  }
  FAIL("no error");
  return "";
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

}  // namespace

TEST_CASE("args: values apart or after '=', short forms, flags, positionals anywhere, the last of a repeated "
          "option winning") {
  Args a("pbls test", "A test command.");
  declare(a);
  parse(a, {"--spp", "4", "--seed=9", "s.json", "-o", "x", "--quiet", "--alpha=0.1", "--alpha", "0.2"});
  CHECK(a.positional() == std::vector<std::string>{"s.json"});
  CHECK(a.get_int("spp") == 4);
  CHECK(a.integer("seed") == 9);
  CHECK(a.get("out") == "x");
  CHECK(a.number("alpha") == 0.2);
  CHECK(a.flag("quiet"));
  CHECK_FALSE(a.flag("no-cache"));

  Args b("pbls test", "A test command.");
  declare(b);
  parse(b, {"s.json", "-ox", "--out", "y", "--seed", "010"});
  CHECK(b.value("out") == "y");
  // Decimal, as before CLI11 (whose own reading of integers takes 010 as octal).
  CHECK(b.integer("seed") == 10);

  // A negative number is a positional, and "--" ends the options.
  Args c("pbls test", "A test command.");
  declare(c);
  parse(c, {"-5"});
  CHECK(c.positional() == std::vector<std::string>{"-5"});
  Args d("pbls test", "A test command.");
  declare(d);
  parse(d, {"--", "-x.json"});
  CHECK(d.positional() == std::vector<std::string>{"-x.json"});
}

TEST_CASE("args: absent options read as their declared defaults, get() as nothing") {
  Args a("pbls test", "A test command.");
  declare(a);
  parse(a, {"s.json"});
  CHECK_FALSE(a.get("out"));
  CHECK(a.value("out") == "out");
  CHECK_FALSE(a.get_int("spp"));
  CHECK(a.integer("seed") == 7);
  CHECK(a.number("alpha") == 0.01);
  CHECK(a.value("sign") == "winding");
  CHECK(a.resolution("resolution").width == 640);
  CHECK(a.resolution("resolution").height == 480);
  CHECK(a.get_or("cache-dir", "fallback") == "fallback");
  // Reading what is not declared, or as another type, is the program's bug.
  CHECK_THROWS_AS((void)a.get("nope"), std::logic_error);
  CHECK_THROWS_AS((void)a.get_int("alpha"), std::logic_error);
  CHECK_THROWS_AS((void)a.value("spp"), std::logic_error);
}

TEST_CASE("args: an unknown option is named, with the nearest valid one and the list of all") {
  const std::string m = error_of({"s.json", "--sede", "3"});
  CHECK(m.rfind("pbls test: unknown option --sede (did you mean --seed?); valid options: ", 0) == 0);
  CHECK(contains(m, "--alpha, --cache-dir, --from-json, --help (-h), --no-cache, --out (-o), --quiet, --resolution, "
                    "--seed, --sign, --spp"));
  // Reported before the positional it may have pushed out, and in any form.
  CHECK(contains(error_of({"--sede=3"}), "unknown option --sede (did you mean --seed?)"));
  CHECK(contains(error_of({"s.json", "-x"}), "unknown option -x; valid options"));
  CHECK(contains(error_of({"s.json", "--zzzzzz"}), "unknown option --zzzzzz; valid options"));
}

TEST_CASE("args: a bad value names the option, the value and what is valid") {
  CHECK(error_of({"s.json", "--spp", "0"}) == "pbls test: --spp must be an integer in [1, 16777216], got '0'");
  CHECK(error_of({"s.json", "--spp", "2x"}) == "pbls test: --spp must be an integer in [1, 16777216], got '2x'");
  CHECK(error_of({"s.json", "--spp", "99999999999999999999"}) ==
        "pbls test: --spp must be an integer in [1, 16777216], got '99999999999999999999'");
  CHECK(error_of({"s.json", "--alpha", "1"}) == "pbls test: --alpha must be a number in [1e-12, 0.5], got '1'");
  CHECK(error_of({"s.json", "--alpha", "nan"}) == "pbls test: --alpha must be a number in [1e-12, 0.5], got 'nan'");
  CHECK(error_of({"s.json", "--sign", "foo"}) == "pbls test: --sign must be winding or pseudonormal, got 'foo'");
  CHECK(error_of({"s.json", "--resolution", "640x480x"}) ==
        "pbls test: --resolution must be WxH with both in [1, 4096], e.g. 640x480; got '640x480x'");
  CHECK(contains(error_of({"s.json", "--resolution", "0x480"}), "got '0x480'"));
  // An empty value after '=' is the value, not a cue to take the next
  // argument (CLI11's own reading).
  CHECK(error_of({"--spp=", "s.json"}) == "pbls test: --spp must be an integer in [1, 16777216], got ''");
}

TEST_CASE("args: missing and surplus arguments, values and flags out of place, exclusions and needs") {
  CHECK(contains(error_of({}), "pbls test: missing SCENE.json (the scene file)\nusage: pbls test SCENE.json "));
  CHECK(contains(error_of({"a.json", "b.json"}), "pbls test: unexpected argument 'b.json'; the arguments are "
                                                 "SCENE.json and options\nusage: pbls test"));
  CHECK(error_of({"s.json", "--spp"}) == "pbls test: option --spp needs a value (N)");
  CHECK(error_of({"s.json", "-o"}) == "pbls test: option --out needs a value (DIR)");
  CHECK(error_of({"s.json", "--quiet=1"}) == "pbls test: option --quiet takes no value");
  CHECK(error_of({"s.json", "--quiet="}) == "pbls test: option --quiet takes no value");
  CHECK(error_of({"s.json", "--cache-dir", "c", "--no-cache"}) ==
        "pbls test: give --cache-dir or --no-cache, not both");
  CHECK(error_of({"s.json", "--from-json", "r.json"}) == "pbls test: --from-json needs -o DIR");
}

TEST_CASE("args: -h and --help anywhere give the help: every argument's description, default and valid values") {
  for (const char* h : {"-h", "--help"}) {
    Args a("pbls test", "A test command.");
    declare(a);
    std::string text;
    try {
      parse(a, {"--spp", "0", h});
    } catch (const HelpRequested& e) {
      text = e.what();
    }
    CHECK(text == a.help());
  }
  Args a("pbls test", "A test command.");
  declare(a);
  const std::string h = a.help();
  INFO(h);
  CHECK(h.rfind("usage: pbls test SCENE.json [-o DIR] [--spp N] [--seed N] [--alpha A] [--sign METHOD]", 0) == 0);
  CHECK(contains(h, "[--cache-dir DIR | --no-cache]"));
  CHECK(contains(h, "\n\nA test command.\n"));
  CHECK(contains(h, "\narguments:\n  SCENE.json              the scene file\n                          required\n"));
  CHECK(contains(h, "\n  -o, --out DIR           output folder\n                          default: out\n"));
  CHECK(contains(h, "\n  --spp N                 samples per pixel\n"
                    "                          default: the scene's; valid: 1 to 16777216\n"));
  CHECK(contains(h, "default: 0.01; valid: 1e-12 to 0.5"));
  CHECK(contains(h, "default: winding; valid: winding, pseudonormal"));
  CHECK(contains(h, "default: 640x480; valid: W and H 1 to 4096"));
  CHECK(contains(h, "default: none; not with --no-cache"));
  CHECK(contains(h, "default: none; needs --out"));
  CHECK(contains(h, "\n  --quiet                 no summary"));
  CHECK(contains(h, "\n  -h, --help              print this help and exit"));
}

TEST_CASE("args: a declaration without a description or a default, or with a default it rejects, fails any parse") {
  auto fails = [](auto declare_one) {
    Args a("pbls test", "A test command.");
    declare_one(a);
    CHECK_THROWS_AS(parse(a, {"--help"}), std::logic_error);
  };
  fails([](Args& a) { a.add_option("--n", "N", "a number").integer(0, 9); });
  fails([](Args& a) { a.add_option("--n", "N", "").integer(0, 9).default_value(1); });
  fails([](Args& a) { a.add_flag("--f", ""); });
  fails([](Args& a) { a.add_option("--n", "N", "a number").integer(0, 9).default_value(10); });
  fails([](Args& a) { a.add_option("--c", "C", "a choice").choices({"a", "b"}).default_value("c"); });
  fails([](Args& a) { a.add_flag("--f", "a flag").excludes("g"); });
  CHECK_THROWS_AS([] {
    Args a("pbls test", "A test command.");
    a.add_option("out", "DIR", "no dashes").default_value("x");
  }(), std::logic_error);
}
