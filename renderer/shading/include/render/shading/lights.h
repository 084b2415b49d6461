/// @file lights.h
/// @brief The emitters: a quad and a sphere (area lights), the sun, a
/// constant environment and an importance-sampled lat-long environment map.
///
/// Units: radiance in W / (m^2 sr) per RGB channel (scene-linear Rec. 709);
/// the sun is given by its irradiance on a surface facing it (W / m^2).
/// Area lights emit on the side of their outward normal only, unless
/// two_sided. pdf() returns exactly the density sample() would have given
/// the same direction (both are computed by the same code). As light.h
/// says, the area lights' pdf() assumes that wi does reach the light at
/// on_light: it does not intersect the light again.
#pragma once

#include "render/shading/distribution.h"
#include "render/shading/light.h"

#include <optional>
#include <string>
#include <vector>

namespace pbls::render {

// --------------------------------------------------------------------------
// Quad

struct QuadLightParams {
  Vec3f corner = Vec3f::Zero();
  Vec3f edge_u = Vec3f(1, 0, 0);
  Vec3f edge_v = Vec3f(0, 1, 0);
  Spectrum radiance = Spectrum::Ones();  ///< finite, >= 0
  bool two_sided = false;                ///< else emits along cross(edge_u, edge_v) only
};

/// A parallelogram corner + s edge_u + t edge_v, s, t in [0, 1].
///
/// Sampling: a rectangle (edges orthogonal to within 1e-4 of their lengths)
/// is sampled uniformly in the solid angle it subtends (Urena, Fajardo and
/// King 2013, "An Area-Preserving Parametrization for Spherical
/// Rectangles"), computed in double. A non-rectangular parallelogram, or a
/// rectangle subtending less than 1e-6 sr (where the spherical formulas
/// lose their digits and the light is a point for all purposes), is sampled
/// uniformly by area and converted to solid angle: pdf = d^2 / (A |cos|).
class QuadLight final : public Light {
 public:
  explicit QuadLight(const QuadLightParams& params);
  std::optional<LightSample> sample(const Vec3f& p, const Vec2f& u) const override;
  float pdf(const Vec3f& p, const Vec3f& wi, const Vec3f& on_light, const Vec3f& n_light) const override;
  Spectrum radiance(const Vec3f& wi, const Vec3f& n) const override;
  float power(float scene_radius) const override;
  std::string type() const override { return "quad"; }

  const Vec3f& normal() const { return n_; }
  float area() const { return area_; }
  /// Solid angle subtended from p if sampled by solid angle, else 0.
  double spherical_solid_angle(const Vec3f& p) const;

 private:
  bool emits_towards(const Vec3f& p) const;

  QuadLightParams params_;
  Vec3f n_;
  float area_;
  bool rectangle_;
};

// --------------------------------------------------------------------------
// Sphere

struct SphereLightParams {
  Vec3f centre = Vec3f::Zero();
  float radius = 1.0f;                   ///< > 0
  Spectrum radiance = Spectrum::Ones();  ///< finite, >= 0
  bool two_sided = false;                ///< also emits into the sphere
};

/// From outside: uniform in the cone of the visible cap, pdf = 1 / (2 pi
/// (1 - cos theta_max)), sin theta_max = r / d. From inside (only a
/// two-sided sphere lights its inside): uniform by area, pdf = d^2 / (A
/// |cos|).
class SphereLight final : public Light {
 public:
  explicit SphereLight(const SphereLightParams& params);
  std::optional<LightSample> sample(const Vec3f& p, const Vec2f& u) const override;
  float pdf(const Vec3f& p, const Vec3f& wi, const Vec3f& on_light, const Vec3f& n_light) const override;
  Spectrum radiance(const Vec3f& wi, const Vec3f& n) const override;
  float power(float scene_radius) const override;
  std::string type() const override { return "sphere"; }

 private:
  SphereLightParams params_;
};

// --------------------------------------------------------------------------
// Sun

struct SunLightParams {
  Vec3f direction = Vec3f(0, 1, 0);        ///< towards the sun; normalised by the constructor
  Spectrum irradiance = Spectrum::Ones();  ///< W/m^2 on a surface facing the sun
  /// Angular radius in degrees, in [0, 90). 0 is a delta direction; the
  /// real sun's is 0.2665.
  float angular_radius_deg = 0.0f;
};

/// With angular radius 0 a delta light: sample() returns delta = true,
/// pdf = 1, and LightSample::radiance holds the irradiance (so that
/// radiance * f * cos / pdf is the contribution); radiance() is zero.
/// Otherwise a disk of uniform radiance L = E / (pi sin^2 theta_s) (the
/// disk's irradiance at normal incidence is pi L sin^2 theta_s), sampled
/// uniformly in its cone; then it can be hit by escaping rays, and
/// radiance(wi, .) is L inside the cone. Either way is_environment() is
/// true: the sun is at infinity, dist = kInf.
class SunLight final : public Light {
 public:
  explicit SunLight(const SunLightParams& params);
  std::optional<LightSample> sample(const Vec3f& p, const Vec2f& u) const override;
  float pdf(const Vec3f& p, const Vec3f& wi, const Vec3f& on_light, const Vec3f& n_light) const override;
  Spectrum radiance(const Vec3f& wi, const Vec3f& n) const override;
  bool is_environment() const override { return true; }
  bool is_delta() const override { return delta_; }
  float power(float scene_radius) const override;
  std::string type() const override { return "sun"; }

 private:
  bool in_cone(const Vec3f& wi) const;

  Vec3f dir_;
  Frame frame_;
  Spectrum irradiance_;
  Spectrum disk_radiance_;
  float one_minus_cos_;  ///< 1 - cos theta_s
  bool delta_;
};

// --------------------------------------------------------------------------
// Environments

/// Uniform radiance from every direction; sampled uniformly on the sphere.
class ConstantEnvironment final : public Light {
 public:
  explicit ConstantEnvironment(const Spectrum& radiance);
  std::optional<LightSample> sample(const Vec3f& p, const Vec2f& u) const override;
  float pdf(const Vec3f& p, const Vec3f& wi, const Vec3f& on_light, const Vec3f& n_light) const override;
  Spectrum radiance(const Vec3f& wi, const Vec3f& n) const override { return radiance_; }
  bool is_environment() const override { return true; }
  float power(float scene_radius) const override;
  std::string type() const override { return "constant_environment"; }

 private:
  Spectrum radiance_;
};

struct EnvironmentMapParams {
  std::string path;              ///< any format OpenImageIO reads (EXR, HDR, ...)
  float scale = 1.0f;            ///< multiplies the radiance, finite, >= 0
  Mat3f to_world = Mat3f::Identity();  ///< rotation from map to world coordinates
};

/// A lat-long (equirectangular) map. In map coordinates +y is up; texel
/// (u, v) in [0,1)^2, v = 0 the top row, is the direction
///   theta = pi v (from +y), phi = 2 pi u,
///   d = (-sin theta sin phi, cos theta, sin theta cos phi),
/// so the image centre (u = 0.5) looks along -z and u grows towards +x: a
/// camera looking down -z with +y up sees the map the right way round.
///
/// Lookups are nearest-texel (piecewise constant), and the sampling
/// distribution is exactly that function times sin(theta) at the texel
/// centre: p(u, v) is piecewise constant and pdf(omega) = p(u, v) / (2 pi^2
/// sin theta). The weights are the mean of the three channels, so a texel
/// of any non-zero colour can be sampled.
class EnvironmentMap final : public Light {
 public:
  /// Loads params.path with OpenImageIO; throws pbls::Error naming the path
  /// if it is missing, unreadable or holds a non-finite value.
  explicit EnvironmentMap(const EnvironmentMapParams& params);
  /// From texels in memory (row-major, top row first, width x height).
  EnvironmentMap(int width, int height, std::vector<Spectrum> texels, float scale = 1.0f,
                 const Mat3f& to_world = Mat3f::Identity());

  std::optional<LightSample> sample(const Vec3f& p, const Vec2f& u) const override;
  float pdf(const Vec3f& p, const Vec3f& wi, const Vec3f& on_light, const Vec3f& n_light) const override;
  Spectrum radiance(const Vec3f& wi, const Vec3f& n) const override;
  bool is_environment() const override { return true; }
  float power(float scene_radius) const override;
  std::string type() const override { return "environment_map"; }

  int width() const { return width_; }
  int height() const { return height_; }
  /// World direction of map coordinates (u, v), and its inverse.
  Vec3f direction(const Vec2f& uv) const;
  Vec2f uv(const Vec3f& wi) const;
  float pdf(const Vec3f& wi) const;

 private:
  void init(const Mat3f& to_world, float scale);
  Spectrum texel(const Vec2f& uv) const;

  int width_ = 0, height_ = 0;
  std::vector<Spectrum> texels_;
  Mat3f to_world_ = Mat3f::Identity();
  std::optional<Distribution2D> distribution_;
  float power_integral_ = 0.0f;  ///< int L dOmega (luminance)
};

}  // namespace pbls::render
