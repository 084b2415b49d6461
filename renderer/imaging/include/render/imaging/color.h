/// @file color.h
/// @brief Display transforms with OpenColorIO: exposure, display/view
/// transform, 8-bit encoding.
///
/// Which OCIO config is used, first match wins:
///   1. DisplaySettings::config, when not empty (a file path);
///   2. the file named by the environment variable $OCIO, when set and not
///      empty (as every OCIO-aware studio tool does);
///   3. the config shipped with pbls (renderer/imaging/ocio/config.ocio),
///      compiled into the library, so no file is needed at run time.
/// The shipped config's working space (role scene_linear) is lin_rec709
/// (scene-linear Rec.709 primaries, D65); it has one display, "sRGB", with
/// the views
///   "Standard"  the sRGB encoding (IEC 61966-2-1) of the linear values, no
///               tone curve: 0.18 encodes to 118 of 255, 1.0 and above to 255;
///   "Filmic"    the ACES 1.0 SDR-video output transform (reference rendering
///               transform and 100-nit output transform, OCIO builtin
///               "ACES-OUTPUT - ACES2065-1_to_CIE-XYZ-D65 - SDR-VIDEO_1.0"),
///               then the sRGB encoding: mid grey 0.18 encodes to about 91,
///               1.0 to about 207, and highlights roll off towards white
///               instead of clipping at 1.0;
///   "Raw"       no transform (data, for inspecting normals or depth).
/// The input of every view is the config's scene_linear role.
#pragma once

#include "render/imaging/image.h"

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace pbls::render {

/// The text of the shipped OCIO config (renderer/imaging/ocio/config.ocio).
std::string_view shipped_ocio_config();

/// A display/view transform with its exposure, built once and applied to any
/// number of images (the OCIO processor is cached inside). Throws
/// pbls::Error when the config cannot be loaded (the message says which
/// config and why), when the display or view is unknown (the message lists
/// the valid ones), or when the exposure is not finite.
class DisplayProcessor {
 public:
  explicit DisplayProcessor(const DisplaySettings& settings);

  /// Scales linear RGB by 2^exposure (in scene-linear, before the view) and
  /// applies the view. The result is display-encoded RGB, not clamped (the
  /// Standard view maps 2.0 above 1.0). Throws pbls::Error if the image is
  /// not 3-channel or holds NaN or Inf (naming the first such pixel).
  Image apply(const Image& linear_rgb) const;

  /// Which config is in use, for messages: "the shipped pbls config",
  /// "$OCIO ('/path')" or "config file '/path'".
  const std::string& config_origin() const;
  const DisplaySettings& settings() const;

 private:
  struct Impl;
  std::shared_ptr<const Impl> impl_;
};

/// The displays of the config chosen by `settings` (its display and view
/// fields are ignored), and the views of one of them. Throw as
/// DisplayProcessor does.
std::vector<std::string> ocio_displays(const DisplaySettings& settings);
std::vector<std::string> ocio_views(const DisplaySettings& settings, const std::string& display);

/// Display-encoded values to 8-bit code values: clamp to [0, 1], multiply by
/// 255, round to nearest; NaN or Inf throws pbls::Error. No dither: regression images stay bit-exact and
/// the quantisation error is at most half a code value (smooth dark
/// gradients may band; the EXR keeps the full precision).
std::vector<std::uint8_t> encode_8bit(const Image& display);

/// Writes 8-bit code values (channels 1, 3 or 4, interleaved, row 0 at the
/// top) as a PNG tagged sRGB, atomically (see atomic_file.h). read_layers
/// (image.h) decodes such a file back with the sRGB EOTF: display-linear
/// light, which equals the scene values only for the Standard view. With a
/// `batch` the file appears at batch->commit().
void write_png_8bit(const std::string& path, int width, int height, int channels,
                    const std::vector<std::uint8_t>& pixels, AtomicBatch* batch = nullptr);

}  // namespace pbls::render
