// Parameter checks shared by the materials and lights: each throws
// pbls::Error as "<owner>: <name> must be <condition>, got <value>".
#pragma once

#include "pbls/base/error.h"
#include "render/shading/math.h"

#include <cmath>
#include <sstream>
#include <string>

namespace pbls::render::detail {

inline std::string to_string(const Spectrum& s) {
  std::ostringstream os;
  os << "(" << s[0] << ", " << s[1] << ", " << s[2] << ")";
  return os.str();
}
inline std::string to_string(const Vec3f& v) {
  std::ostringstream os;
  os << "(" << v[0] << ", " << v[1] << ", " << v[2] << ")";
  return os.str();
}
inline std::string to_string(float x) {
  std::ostringstream os;
  os << x;
  return os.str();
}

[[noreturn]] inline void fail(const std::string& owner, const std::string& name, const std::string& condition,
                              const std::string& value) {
  throw Error(owner + ": " + name + " must be " + condition + ", got " + value);
}

inline void check_unit_spectrum(const std::string& owner, const std::string& name, const Spectrum& s) {
  for (int c = 0; c < 3; ++c) {
    if (!(std::isfinite(s[c]) && s[c] >= 0.0f && s[c] <= 1.0f)) fail(owner, name, "in [0, 1]", to_string(s));
  }
}

inline void check_nonnegative_spectrum(const std::string& owner, const std::string& name, const Spectrum& s) {
  for (int c = 0; c < 3; ++c) {
    if (!(std::isfinite(s[c]) && s[c] >= 0.0f)) fail(owner, name, "finite and >= 0", to_string(s));
  }
}

inline void check_positive_spectrum(const std::string& owner, const std::string& name, const Spectrum& s) {
  for (int c = 0; c < 3; ++c) {
    if (!(std::isfinite(s[c]) && s[c] > 0.0f)) fail(owner, name, "finite and > 0", to_string(s));
  }
}

inline void check_unit_interval(const std::string& owner, const std::string& name, float x) {
  if (!(std::isfinite(x) && x >= 0.0f && x <= 1.0f)) fail(owner, name, "in [0, 1]", to_string(x));
}

inline void check_positive(const std::string& owner, const std::string& name, float x) {
  if (!(std::isfinite(x) && x > 0.0f)) fail(owner, name, "finite and > 0", to_string(x));
}

inline void check_finite(const std::string& owner, const std::string& name, const Vec3f& v) {
  if (!v.allFinite()) fail(owner, name, "finite", to_string(v));
}

}  // namespace pbls::render::detail
