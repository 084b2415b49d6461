/// @file format.h
/// @brief The short number format of error messages: 6 significant digits,
/// enough to tell a bad value from a near-miss without printing noise.
#pragma once

#include <sstream>
#include <string>

namespace pbls {

inline std::string format_number(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

}  // namespace pbls
