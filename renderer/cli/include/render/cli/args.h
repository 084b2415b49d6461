/// @file args.h
/// @brief A small command-line option parser shared by the subcommands.
///
/// Options are `--name value` or `--name=value` (one-letter ones also
/// `-n value`), flags are `--name`; anything else is positional. Every option a command accepts is declared first, so
/// an unknown or misspelt option is an error that lists the valid ones.
#pragma once

#include "pbls/base/error.h"

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace pbls::app {

/// Thrown by Args for --help or -h: main prints what() (the command and its
/// options) on stdout and exits 0.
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

class Args {
 public:
  /// `command` names the subcommand in messages ("pbls render").
  Args(std::string command, int argc, char** argv, const std::vector<std::string>& value_options,
       const std::vector<std::string>& flags);

  bool flag(const std::string& name) const;
  std::optional<std::string> get(const std::string& name) const;
  std::string get_or(const std::string& name, const std::string& def) const;
  /// Integer option in [lo, hi]; the message names the option and the range.
  std::optional<long long> get_int(const std::string& name, long long lo, long long hi) const;
  std::optional<double> get_double(const std::string& name, double lo, double hi) const;
  const std::vector<std::string>& positional() const { return positional_; }
  const std::string& command() const { return command_; }

 private:
  std::string command_;
  std::map<std::string, std::string> values_;
  std::vector<std::string> flags_set_;
  std::vector<std::string> positional_;
};

}  // namespace pbls::app
