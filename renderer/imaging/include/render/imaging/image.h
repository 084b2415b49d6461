/// @file image.h
/// @brief Float images, the layers a render produces, and writing them.
///
/// A render is a set of layers of equal size: colour (linear RGB), and on
/// request the variance of each pixel's mean estimate (RGB, the sample
/// variance divided by the sample count, used by the noise-aware image
/// comparison), albedo (RGB), normal (XYZ, world space) and depth (one
/// channel, camera-ray distance to the first hit, 0 where nothing is hit).
/// Files are written to a temporary name beside the target and renamed, so an
/// interrupted render never leaves a truncated image under the final name.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace pbls {
class AtomicBatch;
}

namespace pbls::render {

class Image {
 public:
  Image() = default;
  Image(int width, int height, int channels, float fill = 0.0f)
      : w_(width), h_(height), c_(channels), data_(size_t(width) * size_t(height) * size_t(channels), fill) {}
  int width() const { return w_; }
  int height() const { return h_; }
  int channels() const { return c_; }
  bool empty() const { return data_.empty(); }
  float* pixel(int x, int y) { return data_.data() + (size_t(y) * size_t(w_) + size_t(x)) * size_t(c_); }
  const float* pixel(int x, int y) const { return data_.data() + (size_t(y) * size_t(w_) + size_t(x)) * size_t(c_); }
  std::vector<float>& data() { return data_; }
  const std::vector<float>& data() const { return data_; }

 private:
  int w_ = 0, h_ = 0, c_ = 0;
  std::vector<float> data_;
};

struct RenderLayers {
  Image color;     ///< RGB, required
  Image variance;  ///< RGB, optional (empty when not requested)
  Image albedo;    ///< RGB, optional
  Image normal;    ///< XYZ, optional
  Image depth;     ///< 1 channel, optional
  /// Written as EXR header attributes (seed, spp, scene, renderer version...).
  std::map<std::string, std::string> metadata;
};

/// Multi-layer linear EXR (half for colour-like layers is not used: all
/// float). Layer names: R,G,B; variance.R/G/B; albedo.R/G/B; normal.X/Y/Z;
/// depth.Z. Throws pbls::Error naming the path on failure. With a `batch`
/// the file appears at batch->commit() (pbls/base/atomic_file.h).
void write_exr(const std::string& path, const RenderLayers& layers, AtomicBatch* batch = nullptr);

/// Reads what write_exr wrote (and any RGB(A) EXR, HDR or PNG: missing
/// layers stay empty). Throws pbls::Error naming the path on failure.
RenderLayers read_layers(const std::string& path);

struct DisplaySettings {
  std::string config;                 ///< OCIO config path; empty: $OCIO, else the shipped config
  std::string display = "sRGB";
  std::string view = "Standard";      ///< "Standard" (plain sRGB) or "Filmic" (ACES-style tone curve)
  float exposure = 0.0f;              ///< stops, applied in scene-linear before the view
};

/// Applies exposure and the OpenColorIO display/view transform to linear RGB
/// and writes an 8-bit PNG.
void write_display_png(const std::string& path, const Image& linear_rgb, const DisplaySettings& settings);

}  // namespace pbls::render
