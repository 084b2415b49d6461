// EXR and PNG input and output through OpenImageIO (image.h, color.h).
#include "exr_channels.h"
#include "pbls/base/atomic_file.h"
#include "render/imaging/color.h"
#include "render/imaging/image.h"

#include "pbls/base/error.h"

#include <OpenImageIO/imageio.h>

#include <array>
#include <cmath>
#include <cstring>

namespace pbls::render {

namespace {

namespace OIIO = OIIO_NAMESPACE;

// The layers of RenderLayers and their EXR channel names (image.h).
struct LayerDesc {
  const char* name;
  Image RenderLayers::*member;
  int channels;
  std::array<const char*, 3> suffix;
};

const LayerDesc kLayers[] = {
    {"color", &RenderLayers::color, 3, {"R", "G", "B"}},
    {"variance", &RenderLayers::variance, 3, {"R", "G", "B"}},
    {"albedo", &RenderLayers::albedo, 3, {"R", "G", "B"}},
    {"normal", &RenderLayers::normal, 3, {"X", "Y", "Z"}},
    {"depth", &RenderLayers::depth, 1, {"Z", nullptr, nullptr}},
};

std::string channel_name(const LayerDesc& l, int c) {
  return l.member == &RenderLayers::color ? std::string(l.suffix[size_t(c)])
                                          : std::string(l.name) + "." + l.suffix[size_t(c)];
}

std::string size_text(const Image& im) {
  return std::to_string(im.width()) + "x" + std::to_string(im.height()) + "x" + std::to_string(im.channels());
}

void check_layers(const std::string& path, const RenderLayers& layers) {
  const Image& c = layers.color;
  if (c.empty() || c.channels() != 3)
    throw Error("cannot write '" + path + "': the colour layer must be a non-empty RGB image, got " + size_text(c));
  for (const auto& l : kLayers) {
    const Image& im = layers.*l.member;
    if (im.empty()) continue;
    if (im.width() != c.width() || im.height() != c.height() || im.channels() != l.channels)
      throw Error("cannot write '" + path + "': layer " + l.name + " is " + size_text(im) + ", expected " +
                  std::to_string(c.width()) + "x" + std::to_string(c.height()) + "x" + std::to_string(l.channels));
  }
  for (const auto& [key, value] : layers.metadata)
    if (key.empty()) throw Error("cannot write '" + path + "': metadata has an empty key");
}

// The sRGB EOTF (IEC 61966-2-1): code value in [0, 1] to linear.
float srgb_to_linear(float v) { return v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f); }

}  // namespace

void detail::write_exr_channels(const std::string& path, int width, int height, const std::vector<std::string>& names,
                                const std::vector<float>& data, const std::map<std::string, std::string>& metadata,
                                AtomicBatch* batch) {
  if (data.size() != size_t(width) * size_t(height) * names.size())
    throw Error("cannot write '" + path + "': pixel buffer size does not match " + std::to_string(width) + "x" +
                std::to_string(height) + "x" + std::to_string(names.size()));
  pbls::write_atomically(path, [&](const std::string& tmp) {
    // The format is named, not inferred: the temporary's name has no .exr.
    auto out = OIIO::ImageOutput::create("openexr");
    if (!out) throw Error("OpenImageIO has no OpenEXR writer: " + OIIO::geterror());
    OIIO::ImageSpec spec(width, height, int(names.size()), OIIO::TypeDesc::FLOAT);
    spec.channelnames = names;
    spec.alpha_channel = -1;
    spec.z_channel = -1;
    spec.attribute("compression", "zip");
    // Rec.709 primaries and D65 white (x, y pairs: R, G, B, white), the
    // working space of the renderer, so other tools read the colours right.
    const float chroma[8] = {0.64f, 0.33f, 0.30f, 0.60f, 0.15f, 0.06f, 0.3127f, 0.3290f};
    spec.attribute("chromaticities", OIIO::TypeDesc(OIIO::TypeDesc::FLOAT, 8), chroma);
    for (const auto& [key, value] : metadata) spec.attribute(kMetadataPrefix + key, value);
    if (!out->open(tmp, spec)) throw Error(out->geterror());
    if (!out->write_image(OIIO::TypeDesc::FLOAT, data.data())) {
      const std::string e = out->geterror();
      out->close();
      throw Error(e);
    }
    if (!out->close()) throw Error(out->geterror());
  }, batch);
}

void write_exr(const std::string& path, const RenderLayers& layers, AtomicBatch* batch) {
  check_layers(path, layers);
  const int w = layers.color.width(), h = layers.color.height();
  std::vector<std::string> names;
  std::vector<const LayerDesc*> present;
  for (const auto& l : kLayers)
    if (!(layers.*l.member).empty()) {
      present.push_back(&l);
      for (int c = 0; c < l.channels; ++c) names.push_back(channel_name(l, c));
    }
  const size_t n = names.size();
  std::vector<float> data(size_t(w) * size_t(h) * n);
  size_t offset = 0;
  for (const LayerDesc* l : present) {
    const Image& im = layers.*(l->member);
    for (size_t p = 0; p < size_t(w) * size_t(h); ++p)
      for (int c = 0; c < l->channels; ++c)
        data[p * n + offset + size_t(c)] = im.data()[p * size_t(l->channels) + size_t(c)];
    offset += size_t(l->channels);
  }
  detail::write_exr_channels(path, w, h, names, data, layers.metadata, batch);
}

RenderLayers read_layers(const std::string& path) {
  // Keep PNG's unassociated alpha as stored; OpenImageIO would otherwise
  // premultiply the colour by it.
  OIIO::ImageSpec hints;
  hints.attribute("oiio:UnassociatedAlpha", 1);
  auto in = OIIO::ImageInput::open(path, &hints);
  if (!in) throw Error("cannot read '" + path + "': " + OIIO::geterror());
  const OIIO::ImageSpec spec = in->spec();
  if (spec.deep) throw Error("cannot read '" + path + "': deep images are not supported");
  if (spec.depth > 1) throw Error("cannot read '" + path + "': volume images are not supported");
  const int w = spec.width, h = spec.height, n = spec.nchannels;
  if (w <= 0 || h <= 0 || n <= 0) throw Error("cannot read '" + path + "': empty image");
  std::vector<float> buf(size_t(w) * size_t(h) * size_t(n));
  if (!in->read_image(0, 0, 0, n, OIIO::TypeDesc::FLOAT, buf.data())) {
    const std::string e = in->geterror();
    throw Error("cannot read '" + path + "': " + (e.empty() ? std::string("read failed") : e));
  }
  in->close();

  auto find = [&](const std::string& name) {
    for (int c = 0; c < n; ++c)
      if (spec.channelnames[size_t(c)] == name) return c;
    return -1;
  };
  auto all_channels = [&] {
    std::string s;
    for (const auto& c : spec.channelnames) s += (s.empty() ? "" : ", ") + c;
    return s;
  };
  auto fill = [&](Image& im, const std::vector<int>& src) {
    im = Image(w, h, int(src.size()));
    for (size_t p = 0; p < size_t(w) * size_t(h); ++p)
      for (size_t c = 0; c < src.size(); ++c) im.data()[p * src.size() + c] = buf[p * size_t(n) + size_t(src[c])];
  };

  RenderLayers out;
  for (const auto& l : kLayers) {
    std::vector<int> src;
    for (int c = 0; c < l.channels; ++c)
      if (int i = find(channel_name(l, c)); i >= 0) src.push_back(i);
    if (src.empty()) continue;
    if (int(src.size()) != l.channels)
      throw Error("cannot read '" + path + "': layer " + l.name + " is incomplete (channels: " + all_channels() + ")");
    fill(out.*l.member, src);
  }
  if (out.color.empty()) {
    // A grey image: one channel (Y, or unnamed), optionally with alpha.
    const int alpha = spec.alpha_channel;
    const int colour_channels = n - (alpha >= 0 ? 1 : 0);
    int grey = find("Y");
    if (grey < 0 && colour_channels == 1) grey = (alpha == 0 ? 1 : 0);
    if (grey < 0)
      throw Error("cannot read '" + path + "': no colour channels (R,G,B or Y); channels: " + all_channels());
    fill(out.color, {grey, grey, grey});
  }

  // Integer files (PNG, JPEG, TIFF) store display-encoded code values; decode
  // them to linear so that RenderLayers::color is linear as documented.
  // OpenImageIO names the encoding in oiio:ColorSpace ("sRGB" for PNG
  // unless a gAMA chunk says otherwise, then oiio:Gamma holds the exponent).
  if (!spec.format.is_floating_point()) {
    const std::string cs = spec.get_string_attribute("oiio:ColorSpace");
    const float gamma = spec.get_float_attribute("oiio:Gamma", 0.0f);
    if (cs == "sRGB") {
      for (float& v : out.color.data()) v = srgb_to_linear(v);
    } else if (gamma > 0.0f) {
      for (float& v : out.color.data()) v = std::pow(v, gamma);
    }
  }

  for (const auto& p : spec.extra_attribs) {
    const std::string name = p.name().string();
    const size_t k = std::strlen(detail::kMetadataPrefix);
    if (name.size() > k && name.compare(0, k, detail::kMetadataPrefix) == 0 && p.type() == OIIO::TypeDesc::STRING)
      out.metadata[name.substr(k)] = p.get_string();
  }
  return out;
}

void write_png_8bit(const std::string& path, int width, int height, int channels,
                    const std::vector<std::uint8_t>& pixels, AtomicBatch* batch) {
  if (width <= 0 || height <= 0 || !(channels == 1 || channels == 3 || channels == 4))
    throw Error("cannot write '" + path + "': bad PNG shape " + std::to_string(width) + "x" + std::to_string(height) +
                "x" + std::to_string(channels));
  if (pixels.size() != size_t(width) * size_t(height) * size_t(channels))
    throw Error("cannot write '" + path + "': pixel buffer size does not match the image size");
  pbls::write_atomically(path, [&](const std::string& tmp) {
    auto out = OIIO::ImageOutput::create("png");
    if (!out) throw Error("OpenImageIO has no PNG writer: " + OIIO::geterror());
    OIIO::ImageSpec spec(width, height, channels, OIIO::TypeDesc::UINT8);
    spec.alpha_channel = channels == 4 ? 3 : -1;
    spec.attribute("oiio:ColorSpace", "sRGB");
    spec.attribute("oiio:UnassociatedAlpha", 1);
    if (!out->open(tmp, spec)) throw Error(out->geterror());
    if (!out->write_image(OIIO::TypeDesc::UINT8, pixels.data())) {
      const std::string e = out->geterror();
      out->close();
      throw Error(e);
    }
    if (!out->close()) throw Error(out->geterror());
  }, batch);
}

}  // namespace pbls::render
