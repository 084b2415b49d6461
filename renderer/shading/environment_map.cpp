#include "render/shading/lights.h"
#include "validate.h"

#include <OpenImageIO/imageio.h>

#include <cmath>

namespace pbls::render {

namespace {

void check_rotation(const Mat3f& r) {
  const float err = (r.transpose() * r - Mat3f::Identity()).cwiseAbs().maxCoeff();
  if (!r.allFinite() || !(err < 1e-4f) || !(r.determinant() > 0.0f)) {
    throw Error("environment map: to_world must be a rotation (orthonormal, determinant +1)");
  }
}

}  // namespace

EnvironmentMap::EnvironmentMap(const EnvironmentMapParams& params) {
  const std::string& path = params.path;
  auto in = OIIO::ImageInput::open(path);
  if (!in) {
    throw Error("environment map \"" + path + "\": cannot open (" + OIIO::geterror() + ")");
  }
  const OIIO::ImageSpec& spec = in->spec();
  width_ = spec.width;
  height_ = spec.height;
  const int nch = spec.nchannels;
  if (width_ < 1 || height_ < 1 || nch < 1) {
    throw Error("environment map \"" + path + "\": empty image");
  }
  std::vector<float> pixels(static_cast<size_t>(width_) * height_ * nch);
  if (!in->read_image(0, 0, 0, nch, OIIO::TypeDesc::FLOAT, pixels.data())) {
    throw Error("environment map \"" + path + "\": cannot read pixels (" + in->geterror() + ")");
  }
  in->close();
  texels_.resize(static_cast<size_t>(width_) * height_);
  for (size_t i = 0; i < texels_.size(); ++i) {
    const float* px = &pixels[i * nch];
    // One channel is grey; otherwise the first three are R, G, B (alpha and
    // any further channels are ignored).
    texels_[i] = nch >= 3 ? Spectrum(px[0], px[1], px[2]) : Spectrum::Constant(px[0]);
    if (!is_finite(texels_[i])) {
      throw Error("environment map \"" + path + "\": pixel (" + std::to_string(i % width_) + ", " +
                  std::to_string(i / width_) + ") is not finite");
    }
  }
  init(params.to_world, params.scale);
}

EnvironmentMap::EnvironmentMap(int width, int height, std::vector<Spectrum> texels, float scale,
                               const Mat3f& to_world)
    : width_(width), height_(height), texels_(std::move(texels)) {
  if (width < 1 || height < 1 || texels_.size() != static_cast<size_t>(width) * static_cast<size_t>(height)) {
    throw Error("environment map: " + std::to_string(texels_.size()) + " texels do not fill " +
                std::to_string(width) + " x " + std::to_string(height));
  }
  for (const Spectrum& t : texels_) {
    if (!is_finite(t)) throw Error("environment map: a texel is not finite");
  }
  init(to_world, scale);
}

void EnvironmentMap::init(const Mat3f& to_world, float scale) {
  check_rotation(to_world);
  if (!(std::isfinite(scale) && scale >= 0.0f)) {
    detail::fail("environment map", "scale", "finite and >= 0", detail::to_string(scale));
  }
  to_world_ = to_world;
  std::vector<float> weights(texels_.size());
  double power = 0.0;
  for (int y = 0; y < height_; ++y) {
    const double theta0 = M_PI * y / height_, theta1 = M_PI * (y + 1) / height_;
    // sin(theta) at the row centre: the Jacobian of the lat-long map,
    // dOmega = 2 pi^2 sin(theta) du dv.
    const float sin_theta = static_cast<float>(std::sin(0.5 * (theta0 + theta1)));
    const double texel_solid_angle = 2.0 * M_PI / width_ * (std::cos(theta0) - std::cos(theta1));
    for (int x = 0; x < width_; ++x) {
      const size_t i = static_cast<size_t>(y) * width_ + x;
      // Negative values (ringing of filtered HDR images) emit nothing.
      texels_[i] = (texels_[i] * scale).max(0.0f);
      weights[i] = texels_[i].mean() * sin_theta;
      power += luminance(texels_[i]) * texel_solid_angle;
    }
  }
  power_integral_ = static_cast<float>(power);
  distribution_.emplace(weights, width_, height_);
}

Vec3f EnvironmentMap::direction(const Vec2f& uv) const {
  const float theta = kPi * uv.y(), phi = 2.0f * kPi * uv.x();
  const float st = std::sin(theta);
  return to_world_ * Vec3f(-st * std::sin(phi), std::cos(theta), st * std::cos(phi));
}

Vec2f EnvironmentMap::uv(const Vec3f& wi) const {
  const Vec3f d = to_world_.transpose() * wi;
  const float theta = std::acos(std::clamp(d.y(), -1.0f, 1.0f));
  float phi = std::atan2(-d.x(), d.z());
  if (phi < 0.0f) phi += 2.0f * kPi;
  const float below_one = 0x1.fffffep-1f;
  return Vec2f(std::min(phi * (0.5f * kInvPi), below_one), std::min(theta * kInvPi, below_one));
}

Spectrum EnvironmentMap::texel(const Vec2f& uv) const {
  const int x = std::clamp(static_cast<int>(uv.x() * width_), 0, width_ - 1);
  const int y = std::clamp(static_cast<int>(uv.y() * height_), 0, height_ - 1);
  return texels_[static_cast<size_t>(y) * width_ + x];
}

float EnvironmentMap::pdf(const Vec3f& wi) const {
  if (!(distribution_->integral() > 0.0f)) return 0.0f;
  const Vec3f d = to_world_.transpose() * wi;
  const float sin_theta = std::sqrt(d.x() * d.x() + d.z() * d.z());
  if (!(sin_theta > 0.0f)) return 0.0f;
  return distribution_->pdf(uv(wi)) / (2.0f * kPi * kPi * sin_theta);
}

std::optional<LightSample> EnvironmentMap::sample(const Vec3f&, const Vec2f& u) const {
  if (!(distribution_->integral() > 0.0f)) return std::nullopt;
  const Distribution2D::Sample s = distribution_->sample(u);
  LightSample ls;
  ls.wi = direction(s.uv).normalized();
  // Density and radiance recomputed from the direction, so that they agree
  // exactly with pdf() and radiance() for the same wi even where rounding
  // moves a point sampled on a texel's edge into its neighbour.
  ls.pdf = pdf(ls.wi);
  if (!(ls.pdf > 0.0f) || !std::isfinite(ls.pdf)) return std::nullopt;
  ls.radiance = texel(uv(ls.wi));
  return ls;
}

float EnvironmentMap::pdf(const Vec3f&, const Vec3f& wi, const Vec3f&, const Vec3f&) const { return pdf(wi); }

Spectrum EnvironmentMap::radiance(const Vec3f& wi, const Vec3f&) const { return texel(uv(wi)); }

float EnvironmentMap::power(float scene_radius) const {
  return kPi * scene_radius * scene_radius * power_integral_;
}

}  // namespace pbls::render
