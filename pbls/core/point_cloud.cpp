#include "pbls/core/point_cloud.h"

#include "pbls/base/error.h"

#include <cmath>
#include <sstream>

namespace pbls {

template <int D>
void PointCloud<D>::reserve(size_t n) {
  for (auto& a : pos) a.reserve(n);
  value.reserve(n);
}

template <int D>
void PointCloud<D>::clear() {
  for (auto& a : pos) a.clear();
  value.clear();
  radius.clear();
  for (auto& a : velocity) a.clear();
  radius_enabled = velocity_enabled = false;
}

template <int D>
void PointCloud<D>::push_back(const Vec<D>& p, float s, float r, const Vec<D>& v) {
  for (int k = 0; k < D; ++k) pos[k].push_back(p[k]);
  value.push_back(s);
  if (has_radius()) radius.push_back(r);
  if (has_velocity())
    for (int k = 0; k < D; ++k) velocity[k].push_back(v[k]);
}

template <int D>
void PointCloud<D>::enable_radius(float r) {
  if (!has_radius()) radius.assign(size(), r);
  radius_enabled = true;
}

template <int D>
void PointCloud<D>::enable_velocity() {
  if (!has_velocity())
    for (auto& a : velocity) a.assign(size(), 0.0f);
  velocity_enabled = true;
}

template <int D>
void PointCloud<D>::append(const PointCloud& other, float default_radius) {
  const size_t n0 = size();
  if (other.has_radius()) enable_radius(default_radius);
  if (other.has_velocity()) enable_velocity();
  for (int k = 0; k < D; ++k) pos[k].insert(pos[k].end(), other.pos[k].begin(), other.pos[k].end());
  value.insert(value.end(), other.value.begin(), other.value.end());
  if (has_radius()) {
    if (other.has_radius())
      radius.insert(radius.end(), other.radius.begin(), other.radius.end());
    else
      radius.resize(n0 + other.size(), default_radius);
  }
  if (has_velocity()) {
    for (int k = 0; k < D; ++k) {
      if (other.has_velocity())
        velocity[k].insert(velocity[k].end(), other.velocity[k].begin(), other.velocity[k].end());
      else
        velocity[k].resize(n0 + other.size(), 0.0f);
    }
  }
}

template <int D>
Box<D> PointCloud<D>::bounds() const {
  Box<D> b;
  for (int k = 0; k < D; ++k) {
    for (float c : pos[k]) {
      b.lo[k] = std::min(b.lo[k], c);
      b.hi[k] = std::max(b.hi[k], c);
    }
  }
  return b;
}

template <int D>
void PointCloud<D>::validate(const std::string& what) const {
  const size_t n = size();
  auto fail = [&](size_t i, const std::string& msg) {
    std::ostringstream os;
    os << what << ": point " << i << ": " << msg;
    throw Error(os.str());
  };
  for (int k = 0; k < D; ++k)
    if (pos[k].size() != n) throw Error(what + ": position and value arrays differ in length");
  if (has_radius() && radius.size() != n) throw Error(what + ": radius array has the wrong length");
  for (int k = 0; k < D; ++k)
    if ((has_velocity() || !velocity[k].empty()) && velocity[k].size() != n)
      throw Error(what + ": velocity array has the wrong length");
  static const char* axis = "xyz";
  for (size_t i = 0; i < n; ++i) {
    for (int k = 0; k < D; ++k)
      if (!std::isfinite(pos[k][i]))
        fail(i, std::string("non-finite position coordinate ") + axis[k] + " (" +
                    std::to_string(pos[k][i]) + ")");
    if (!std::isfinite(value[i])) fail(i, "non-finite signed distance value (" + std::to_string(value[i]) + ")");
    if (has_radius() && !(radius[i] > 0.0f && std::isfinite(radius[i])))
      fail(i, "kernel radius must be positive and finite (" + std::to_string(radius[i]) + ")");
    if (has_velocity())
      for (int k = 0; k < D; ++k)
        if (!std::isfinite(velocity[k][i])) fail(i, std::string("non-finite velocity component ") + axis[k]);
  }
}

template <int D>
void PointCloud<D>::permute(const std::vector<uint32_t>& perm) {
  auto apply = [&](std::vector<float>& a) {
    if (a.empty()) return;
    std::vector<float> b(perm.size());
    for (size_t i = 0; i < perm.size(); ++i) b[i] = a[perm[i]];
    a.swap(b);
  };
  for (auto& a : pos) apply(a);
  apply(value);
  apply(radius);
  for (auto& a : velocity) apply(a);
}

template struct PointCloud<1>;
template struct PointCloud<2>;
template struct PointCloud<3>;

}  // namespace pbls
