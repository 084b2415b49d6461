// Display transforms through OpenColorIO (color.h) and the PNG of image.h.
#include "render/imaging/color.h"

#include "pbls/base/error.h"

#include <OpenColorIO/OpenColorIO.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace pbls::render {

namespace OCIO = OCIO_NAMESPACE;

namespace {

struct LoadedConfig {
  OCIO::ConstConfigRcPtr config;
  std::string origin;
};

OCIO::ConstConfigRcPtr shipped_config() {
  // Parsed once; a failure here is a build defect, reported on every call.
  static const OCIO::ConstConfigRcPtr config = [] {
    std::istringstream in{std::string(shipped_ocio_config())};
    return OCIO::Config::CreateFromStream(in);
  }();
  return config;
}

LoadedConfig load_config(const DisplaySettings& s) {
  std::string origin = "the shipped pbls config";
  try {
    if (!s.config.empty()) {
      origin = "config file '" + s.config + "'";
      return {OCIO::Config::CreateFromFile(s.config.c_str()), origin};
    }
    if (const char* env = std::getenv("OCIO"); env != nullptr && *env != '\0') {
      origin = std::string("$OCIO ('") + env + "')";
      return {OCIO::Config::CreateFromFile(env), origin};
    }
    return {shipped_config(), origin};
  } catch (const OCIO::Exception& e) {
    throw Error("cannot load the OpenColorIO config, " + origin + ": " + e.what());
  }
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s.empty() ? "(none)" : s;
}

std::vector<std::string> displays_of(const OCIO::Config& c) {
  std::vector<std::string> d;
  for (int i = 0; i < c.getNumDisplays(); ++i) d.emplace_back(c.getDisplay(i));
  return d;
}

std::vector<std::string> views_of(const OCIO::Config& c, const std::string& display) {
  std::vector<std::string> v;
  for (int i = 0; i < c.getNumViews(display.c_str()); ++i) v.emplace_back(c.getView(display.c_str(), i));
  return v;
}

bool contains(const std::vector<std::string>& v, const std::string& x) {
  for (const auto& s : v)
    if (s == x) return true;
  return false;
}

}  // namespace

struct DisplayProcessor::Impl {
  DisplaySettings settings;
  std::string origin;
  OCIO::ConstCPUProcessorRcPtr cpu;
  float scale = 1.0f;
};

DisplayProcessor::DisplayProcessor(const DisplaySettings& settings) {
  auto impl = std::make_shared<Impl>();
  impl->settings = settings;
  if (!std::isfinite(settings.exposure) || std::abs(settings.exposure) > 100.0f)
    throw Error("display exposure must be a finite number of stops in [-100, 100], got " +
                std::to_string(settings.exposure));
  impl->scale = std::exp2(settings.exposure);
  LoadedConfig lc = load_config(settings);
  impl->origin = lc.origin;
  const OCIO::Config& cfg = *lc.config;
  const auto displays = displays_of(cfg);
  if (!contains(displays, settings.display))
    throw Error("unknown display '" + settings.display + "' in " + lc.origin + "; valid displays: " + join(displays));
  const auto views = views_of(cfg, settings.display);
  if (!contains(views, settings.view))
    throw Error("unknown view '" + settings.view + "' for display '" + settings.display + "' in " + lc.origin +
                "; valid views: " + join(views));
  if (!cfg.hasRole(OCIO::ROLE_SCENE_LINEAR))
    throw Error("the OpenColorIO config, " + lc.origin + ", has no scene_linear role (the renderer's working space)");
  try {
    auto t = OCIO::DisplayViewTransform::Create();
    t->setSrc(OCIO::ROLE_SCENE_LINEAR);
    t->setDisplay(settings.display.c_str());
    t->setView(settings.view.c_str());
    impl->cpu = lc.config->getProcessor(t)->getDefaultCPUProcessor();
  } catch (const OCIO::Exception& e) {
    throw Error("cannot build the display transform '" + settings.display + "' / '" + settings.view + "' of " +
                lc.origin + ": " + e.what());
  }
  impl_ = std::move(impl);
}

const std::string& DisplayProcessor::config_origin() const { return impl_->origin; }
const DisplaySettings& DisplayProcessor::settings() const { return impl_->settings; }

Image DisplayProcessor::apply(const Image& linear_rgb) const {
  if (linear_rgb.empty() || linear_rgb.channels() != 3)
    throw Error("display transform: expected a non-empty RGB image, got " + std::to_string(linear_rgb.width()) + "x" +
                std::to_string(linear_rgb.height()) + "x" + std::to_string(linear_rgb.channels()));
  const int w = linear_rgb.width(), h = linear_rgb.height();
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float* p = linear_rgb.pixel(x, y);
      if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {
        size_t bad = 0;
        for (float v : linear_rgb.data()) bad += std::isfinite(v) ? 0 : 1;
        throw Error("display transform: " + std::to_string(bad) + " NaN or Inf values, the first at pixel (" +
                    std::to_string(x) + ", " + std::to_string(y) + ")");
      }
    }
  Image out = linear_rgb;
  const float scale = impl_->scale;
  const OCIO::CPUProcessor& cpu = *impl_->cpu;
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 16), [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y != r.end(); ++y) {
      float* row = out.pixel(0, y);
      for (int i = 0; i < 3 * w; ++i) row[i] *= scale;
      OCIO::PackedImageDesc desc(row, w, 1, 3);
      cpu.apply(desc);
    }
  });
  return out;
}

std::vector<std::string> ocio_displays(const DisplaySettings& settings) {
  return displays_of(*load_config(settings).config);
}

std::vector<std::string> ocio_views(const DisplaySettings& settings, const std::string& display) {
  const LoadedConfig lc = load_config(settings);
  const auto displays = displays_of(*lc.config);
  if (!contains(displays, display))
    throw Error("unknown display '" + display + "' in " + lc.origin + "; valid displays: " + join(displays));
  return views_of(*lc.config, display);
}

std::vector<std::uint8_t> encode_8bit(const Image& display) {
  std::vector<std::uint8_t> out(display.data().size());
  for (size_t i = 0; i < out.size(); ++i) {
    const float v = display.data()[i];
    if (!std::isfinite(v))
      throw Error("8-bit encoding: NaN or Inf at pixel (" +
                  std::to_string(i / size_t(display.channels()) % size_t(display.width())) + ", " +
                  std::to_string(i / size_t(display.channels()) / size_t(display.width())) + ")");
    const float c = std::clamp(v, 0.0f, 1.0f);
    out[i] = std::uint8_t(c * 255.0f + 0.5f);
  }
  return out;
}

void write_display_png(const std::string& path, const Image& linear_rgb, const DisplaySettings& settings) {
  const Image display = DisplayProcessor(settings).apply(linear_rgb);
  write_png_8bit(path, display.width(), display.height(), 3, encode_8bit(display));
}

}  // namespace pbls::render
