// Pictures of an image comparison (image_diff.h): heat map and raw EXR.
#include "exr_channels.h"
#include "render/imaging/color.h"
#include "render/imaging/image_diff.h"

#include "pbls/base/error.h"

#include <algorithm>
#include <cctype>
#include <cmath>

namespace pbls::render {

Image diff_heatmap(const DiffResult& r) {
  if (r.score.empty() || r.status.size() != size_t(r.width) * size_t(r.height))
    throw Error("diff heat map: the comparison result holds no per-pixel score");
  Image out(r.width, r.height, 3);
  for (int y = 0; y < r.height; ++y)
    for (int x = 0; x < r.width; ++x) {
      float* o = out.pixel(x, y);
      const PixelStatus st = r.status[size_t(y) * size_t(r.width) + size_t(x)];
      const float s = r.score.pixel(x, y)[0];
      if (st == PixelStatus::NonFinite) {
        o[0] = 1.0f, o[1] = 0.0f, o[2] = 1.0f;
      } else if (st == PixelStatus::Fail) {
        // Red at the threshold (s = 1) to yellow at s = 8, log-spaced.
        const float t = std::clamp(std::log2(std::max(s, 1.0f)) / 3.0f, 0.0f, 1.0f);
        o[0] = 1.0f, o[1] = t, o[2] = 0.0f;
      } else {
        // Passing: a dim blue-grey that brightens towards the threshold, at
        // most 0.45 so that it never reads as a failure.
        const float v = 0.08f + 0.37f * std::clamp(s, 0.0f, 1.0f);
        o[0] = 0.8f * v, o[1] = 0.9f * v, o[2] = v;
      }
    }
  return out;
}

void write_diff_image(const std::string& path, const DiffResult& r) {
  std::string ext;
  if (const size_t dot = path.find_last_of('.'); dot != std::string::npos && path.find('/', dot) == std::string::npos)
    ext = path.substr(dot + 1);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  if (ext == "png") {
    const Image heat = diff_heatmap(r);
    write_png_8bit(path, heat.width(), heat.height(), 3, encode_8bit(heat));
    return;
  }
  if (ext != "exr") throw Error("difference image '" + path + "': the name must end in .png or .exr");
  if (r.difference.empty()) throw Error("difference image '" + path + "': the comparison result holds no difference");
  std::vector<std::string> names = {"R", "G", "B"};
  const bool with_z = !r.z.empty();
  if (with_z) names.insert(names.end(), {"z.R", "z.G", "z.B"});
  names.push_back("score.Y");
  const size_t n = names.size();
  const size_t np = size_t(r.width) * size_t(r.height);
  std::vector<float> data(np * n);
  for (size_t p = 0; p < np; ++p) {
    float* o = &data[p * n];
    for (size_t c = 0; c < 3; ++c) o[c] = r.difference.data()[3 * p + c];
    if (with_z)
      for (size_t c = 0; c < 3; ++c) o[3 + c] = r.z.data()[3 * p + c];
    o[n - 1] = r.score.data()[p];
  }
  detail::write_exr_channels(path, r.width, r.height, names, data, {{"verdict", diff_verdict(r)}});
}

}  // namespace pbls::render
