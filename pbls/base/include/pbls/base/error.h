/// @file error.h
/// @brief The one exception type the library throws for bad input.
///
/// Library code never prints and never exits; it throws pbls::Error with a
/// message that says what was wrong and where (point index, file, line, JSON
/// path). Only a program's main prints it and picks the exit code.
#pragma once

#include <stdexcept>
#include <string>

namespace pbls {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace pbls
