/// @file args.h
/// @brief The command line of one subcommand or benchmark, read with CLI11.
///
/// A command declares its positional arguments, options and flags, each with
/// a description, its default (or that it is required, or has none) and the
/// values it accepts; parse() then reads the arguments and help() prints the
/// declarations. CLI11 does the reading: `--name value`, `--name=value`,
/// short forms (`-o value`), flags, `--` before positionals that start with
/// a dash, and a repeated option keeping its last value. Every value is then
/// checked against its declaration here, so a bad one is an error naming the
/// option, the value and what is valid, and since an option exists only by
/// being declared, the help cannot miss one and an unknown option is an
/// error that lists the valid ones.
///
/// Values are read back by the option's long name without dashes ("spp"):
/// get*() give the value as given (none when absent), value(), integer(),
/// number() and resolution() the value given or else the declared default.
#pragma once

#include "pbls/base/error.h"

#include <concepts>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace CLI {
class Option;
}

namespace pbls::app {

/// Thrown by Args::parse for --help or -h: main prints what() (the usage
/// line and every option) on stdout and exits 0.
class HelpRequested : public Error {
 public:
  using Error::Error;
};

/// An error whose command needs an exit code other than main's 1 for
/// pbls::Error (pbls diff exits 1 for "images differ", so its errors exit 2).
class CommandError : public Error {
 public:
  CommandError(const std::string& what, int exit_code) : Error(what), exit_code_(exit_code) {}
  int exit_code() const { return exit_code_; }

 private:
  int exit_code_;
};

/// An image size given as WxH.
struct Resolution {
  int width = 0, height = 0;
};

class OptionSpec;

class Args {
 public:
  /// `command` names the command in messages and help ("pbls render");
  /// `about` is the paragraph help prints under the usage line.
  Args(std::string command, std::string about);
  ~Args();
  Args(const Args&) = delete;
  Args& operator=(const Args&) = delete;

  /// Options declared after this are listed under `title` in the help
  /// (before the first call: "options").
  void group(std::string title);
  /// A required positional argument; positionals are read in the order
  /// declared.
  OptionSpec& add_positional(std::string name, std::string description);
  /// An option with a value. `names` is "--out" or "-o,--out"; `value_name`
  /// is what help shows after it ("DIR").
  OptionSpec& add_option(std::string names, std::string value_name, std::string description);
  /// An option without a value.
  OptionSpec& add_flag(std::string names, std::string description);

  /// Reads the arguments after the command's name (argv holds argc of
  /// them). Throws HelpRequested with help() for -h or --help, else
  /// pbls::Error, prefixed with the command, for an unknown option (listing
  /// the valid ones), a missing or surplus positional (with the usage line),
  /// a missing value, a value out of its range or choices, a flag given a
  /// value, and options that exclude or need each other.
  void parse(int argc, char** argv);

  /// The usage line ("usage: pbls render SCENE.json [--out DIR] ..."),
  /// wrapped, without a final newline.
  std::string usage() const;
  /// Usage line, `about`, then every argument with its description,
  /// default and valid values; no final newline.
  std::string help() const;

  bool flag(const std::string& name) const;
  /// The value as given; empty when the option was not given.
  std::optional<std::string> get(const std::string& name) const;
  std::string get_or(const std::string& name, const std::string& fallback) const;
  std::optional<long long> get_int(const std::string& name) const;
  std::optional<double> get_double(const std::string& name) const;
  std::optional<Resolution> get_resolution(const std::string& name) const;
  /// The value given, else the declared default (an option declared
  /// without one is a programming error: std::logic_error).
  std::string value(const std::string& name) const;
  long long integer(const std::string& name) const;
  double number(const std::string& name) const;
  Resolution resolution(const std::string& name) const;
  /// The positional arguments, in the order declared.
  const std::vector<std::string>& positional() const;
  const std::string& command() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

/// One declared argument. The setters return *this so that a declaration
/// reads as one statement.
class OptionSpec {
 public:
  /// The value must be a decimal integer in [lo, hi].
  OptionSpec& integer(long long lo, long long hi);
  /// The value must be a number in [lo, hi].
  OptionSpec& number(double lo, double hi);
  /// The value must be one of `valid` (listed in this order).
  OptionSpec& choices(std::vector<std::string> valid);
  /// The value must be WxH with both in [1, max].
  OptionSpec& resolution(int max);
  /// The value taken when the option is not given; checked like a given
  /// value (a default outside the range is a programming error, reported by
  /// every parse). Help shows it unless default_text() says more.
  OptionSpec& default_value(std::string text);
  /// A number as the shortest text that reads back as the same double.
  OptionSpec& default_value(double value);
  template <std::integral T>
  OptionSpec& default_value(T value) {
    return default_value(std::to_string(value));
  }
  /// What help shows as the default when the command works it out itself
  /// ("all cores", "the scene's"), or "none" for an option that does
  /// nothing unless given. A value option must have a default, a default
  /// text or be required().
  OptionSpec& default_text(std::string text);
  /// The option must be given.
  OptionSpec& required();
  /// Giving both this and `other` (a long name without dashes) is an error.
  OptionSpec& excludes(std::string other);
  /// This option needs `other` (a long name without dashes) as well.
  OptionSpec& needs(std::string other);

 private:
  friend class Args;
  friend struct Args::Impl;
  enum class Kind { Positional, Flag, Text, Integer, Number, Resolution };
  Kind kind_ = Kind::Text;
  std::string key_;         ///< long name without dashes, or the positional's name
  std::string long_name_;   ///< "--out" (the positional's name for a positional)
  std::string short_name_;  ///< "-o" or empty
  std::string value_name_;  ///< "DIR" in "--out DIR"
  std::string description_;
  long long int_lo_ = 0, int_hi_ = 0;
  double num_lo_ = 0.0, num_hi_ = 0.0;
  int max_size_ = 0;
  std::vector<std::string> choices_;
  std::optional<std::string> default_value_;
  std::string default_text_;
  bool required_ = false;
  std::vector<std::string> excludes_, needs_;
  CLI::Option* cli_ = nullptr;
  std::optional<std::string> given_;  ///< the value given, once parsed and checked
};

}  // namespace pbls::app
