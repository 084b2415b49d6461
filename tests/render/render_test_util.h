// Helpers shared by the render tests: scratch directories and files,
// rendering a scene file with a given number of threads, and a block-mean
// test that complements the per-pixel comparison of the imaging library.
#pragma once

#include "render/imaging/image.h"
#include "render/tracing/pipeline.h"
#include "render/tracing/scene_file.h"

#include "pbls/base/error.h"

#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>

namespace pbls::render::test {

/// An empty directory <build>/tests/render/scratch/<name>, made afresh.
inline std::filesystem::path scratch_dir(const std::string& name) {
  const std::filesystem::path d = std::filesystem::path(PBLS_BINARY_DIR) / "tests" / "render" / "scratch" / name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

inline void write_text(const std::filesystem::path& p, const std::string& text) {
  std::ofstream out(p);
  out << text;
  REQUIRE(out.good());
}

/// The whole file as bytes.
inline std::string read_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

/// The message of the pbls::Error that f throws; "no error" if it returns.
inline std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

/// Loads a scene file and renders it through the pipeline (pipeline.h), in a
/// task arena of `threads` threads (0: the caller's), writing no file.
inline RenderLayers render_file(const std::string& path, const SceneOverrides& over = {}, int threads = 0) {
  RenderOptions options;
  options.threads = threads;
  return render_job(load_scene(path, over), options).layers;
}

/// Mean over all pixels and channels of the colour layer.
inline double image_mean(const Image& img) {
  double s = 0.0;
  for (float v : img.data()) s += double(v);
  return img.data().empty() ? 0.0 : s / double(img.data().size());
}

/// Largest |z| of the differences of block means (block x block pixels,
/// each channel): z = sum(a - b) / sqrt(sum(var_a + var_b)). Pixels are
/// independent (filter importance sampling), so variances of a block's
/// pixels add. A change that is small per pixel but shared by many pixels
/// (a light 5% brighter) is invisible to a per-pixel test at tens of
/// samples and obvious to this one.
struct BlockMeanResult {
  double max_abs_z = 0.0;
  int blocks = 0;
};

inline BlockMeanResult block_mean_test(const RenderLayers& a, const RenderLayers& b, int block) {
  BlockMeanResult r;
  const int w = a.color.width(), h = a.color.height();
  for (int by = 0; by < h; by += block) {
    for (int bx = 0; bx < w; bx += block) {
      for (int c = 0; c < 3; ++c) {
        double diff = 0.0, var = 0.0;
        for (int y = by; y < std::min(by + block, h); ++y) {
          for (int x = bx; x < std::min(bx + block, w); ++x) {
            diff += double(a.color.pixel(x, y)[c]) - double(b.color.pixel(x, y)[c]);
            var += double(a.variance.pixel(x, y)[c]) + double(b.variance.pixel(x, y)[c]);
          }
        }
        // Floors as in image_diff.h: exact-equality passes, rounding does not fail.
        const double z = diff == 0.0 ? 0.0 : diff / std::sqrt(var + 1e-12);
        r.max_abs_z = std::max(r.max_abs_z, std::abs(z));
      }
      ++r.blocks;
    }
  }
  return r;
}

/// |z| a block may reach: two-sided Sidak level for alpha = 0.01 over
/// `tests` normal tests, from the normal tail bound (conservative).
inline double sidak_z(int tests, double alpha = 0.01) {
  const double a1 = 1.0 - std::pow(1.0 - alpha, 1.0 / double(tests));
  // Invert P(|Z| > z) = a1 by bisection on erfc(z / sqrt 2).
  double lo = 0.0, hi = 40.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (std::erfc(mid / std::sqrt(2.0)) > a1 ? lo : hi) = mid;
  }
  return hi;
}

}  // namespace pbls::render::test
