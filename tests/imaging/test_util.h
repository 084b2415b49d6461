// Helpers of the imaging tests: scratch directories and synthetic images.
#pragma once

#include "render/imaging/image.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

namespace pbls::test {

/// A fresh directory under the build tree, removed with its contents. ctest
/// runs test cases in parallel processes, so the name carries the pid.
class TempDir {
 public:
  explicit TempDir(const std::string& name) {
    static std::atomic<int> n{0};
    path_ = std::filesystem::path(PBLS_BINARY_DIR) / "test_tmp" /
            ("imaging-" + name + "-" + std::to_string(::getpid()) + "-" + std::to_string(n++));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  const std::filesystem::path& path() const { return path_; }
  /// Names of the directory's entries, sorted.
  std::vector<std::string> entries() const {
    std::vector<std::string> v;
    for (const auto& e : std::filesystem::directory_iterator(path_)) v.push_back(e.path().filename().string());
    std::sort(v.begin(), v.end());
    return v;
  }

 private:
  std::filesystem::path path_;
};

/// A smooth RGB test pattern with values in [0.1, 0.9].
inline render::Image pattern(int w, int h) {
  render::Image im(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) im.pixel(x, y)[c] = 0.5f + 0.4f * float(std::sin(0.07 * x + 0.11 * y + 2.0 * c));
  return im;
}

/// `mean` plus Gaussian noise of standard deviation `sigma` per value, and
/// the variance layer sigma^2: a render whose noise is exactly known.
inline render::RenderLayers noisy(const render::Image& mean, float sigma, unsigned long long seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> g(0.0f, sigma);
  render::RenderLayers l;
  l.color = mean;
  for (float& v : l.color.data()) v += g(rng);
  l.variance = render::Image(mean.width(), mean.height(), 3, sigma * sigma);
  return l;
}

}  // namespace pbls::test
