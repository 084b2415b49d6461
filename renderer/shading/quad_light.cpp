#include "render/shading/lights.h"
#include "validate.h"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>

namespace pbls::render {

namespace {

using Vec3d = Eigen::Vector3d;

// Below this solid angle (sr) the rectangle is sampled by area: the
// spherical construction subtracts angles of order pi/2 to get S, losing
// about log10(pi / S) of double's 16 digits, and at that size uniform area
// sampling is uniform in solid angle to within the rectangle's angular size.
constexpr double kMinSolidAngle = 1e-6;

// Urena et al. 2013: the rectangle in a frame (x, y along its
// edges, z along its normal, oriented so the rectangle lies at z0 < 0) with
// the shading point at the origin. The four planes through the origin and
// each edge have inner normals n0..n3; the solid angle is the spherical
// quad's area S = g0 + g1 + g2 + g3 - 2 pi from its interior angles g_i.
struct SphericalRectangle {
  Vec3d ex, ey, ez;
  double x0, x1, y0, y1, z0;
  double b0, b1, k, solid_angle;
};

std::optional<SphericalRectangle> spherical_rectangle(const Vec3f& p, const QuadLightParams& q) {
  SphericalRectangle r;
  const Vec3d eu = q.edge_u.cast<double>(), ev = q.edge_v.cast<double>();
  const double lu = eu.norm(), lv = ev.norm();
  r.ex = eu / lu;
  r.ey = ev / lv;
  r.ez = r.ex.cross(r.ey);
  const Vec3d d = (q.corner - p).cast<double>();
  r.x0 = d.dot(r.ex);
  r.y0 = d.dot(r.ey);
  r.z0 = d.dot(r.ez);
  if (r.z0 > 0.0) {
    r.z0 = -r.z0;
    r.ez = -r.ez;
  }
  if (r.z0 == 0.0) return std::nullopt;
  r.x1 = r.x0 + lu;
  r.y1 = r.y0 + lv;
  const Vec3d v00(r.x0, r.y0, r.z0), v01(r.x0, r.y1, r.z0), v10(r.x1, r.y0, r.z0), v11(r.x1, r.y1, r.z0);
  const Vec3d n0 = v00.cross(v10).normalized();
  const Vec3d n1 = v10.cross(v11).normalized();
  const Vec3d n2 = v11.cross(v01).normalized();
  const Vec3d n3 = v01.cross(v00).normalized();
  const auto angle = [](const Vec3d& a, const Vec3d& b) { return std::acos(std::clamp(-a.dot(b), -1.0, 1.0)); };
  const double g0 = angle(n0, n1), g1 = angle(n1, n2), g2 = angle(n2, n3), g3 = angle(n3, n0);
  r.b0 = n0.z();
  r.b1 = n2.z();
  r.k = 2.0 * M_PI - g2 - g3;
  r.solid_angle = g0 + g1 - r.k;
  if (!(r.solid_angle >= kMinSolidAngle)) return std::nullopt;
  return r;
}

// Urena et al. 2013: invert the solid angle of the
// sub-rectangle [x0, xu] for xu, then the cosine-weighted height for yv.
Vec3d sample_spherical_rectangle(const SphericalRectangle& r, const Vec2f& u) {
  const double au = u.x() * r.solid_angle + r.k;
  const double fu = (std::cos(au) * r.b0 - r.b1) / std::sin(au);
  double cu = std::copysign(1.0, fu) / std::sqrt(fu * fu + r.b0 * r.b0);
  cu = std::clamp(cu, -1.0, 1.0);
  double xu = -(cu * r.z0) / std::sqrt(std::max(1e-300, 1.0 - cu * cu));
  xu = std::clamp(xu, r.x0, r.x1);
  const double dd = std::sqrt(xu * xu + r.z0 * r.z0);
  const double h0 = r.y0 / std::sqrt(dd * dd + r.y0 * r.y0);
  const double h1 = r.y1 / std::sqrt(dd * dd + r.y1 * r.y1);
  const double hv = h0 + u.y() * (h1 - h0);
  const double hv2 = hv * hv;
  const double yv = hv2 < 1.0 - 1e-12 ? (hv * dd) / std::sqrt(1.0 - hv2) : r.y1;
  return xu * r.ex + std::clamp(yv, r.y0, r.y1) * r.ey + r.z0 * r.ez;
}

}  // namespace

QuadLight::QuadLight(const QuadLightParams& params) : params_(params) {
  detail::check_finite("quad light", "corner", params.corner);
  detail::check_finite("quad light", "edge_u", params.edge_u);
  detail::check_finite("quad light", "edge_v", params.edge_v);
  detail::check_nonnegative_spectrum("quad light", "radiance", params.radiance);
  const Vec3f c = params.edge_u.cross(params.edge_v);
  area_ = c.norm();
  const float lu = params.edge_u.norm(), lv = params.edge_v.norm();
  if (!(area_ > 1e-7f * lu * lv) || !(area_ > 0.0f)) {
    throw Error("quad light: edge_u " + detail::to_string(params.edge_u) + " and edge_v " +
                detail::to_string(params.edge_v) + " must be non-zero and not parallel");
  }
  n_ = c / area_;
  rectangle_ = std::abs(params.edge_u.dot(params.edge_v)) <= 1e-4f * lu * lv;
}

bool QuadLight::emits_towards(const Vec3f& p) const {
  return params_.two_sided || (p - params_.corner).dot(n_) > 0.0f;
}

double QuadLight::spherical_solid_angle(const Vec3f& p) const {
  if (!rectangle_) return 0.0;
  const auto r = spherical_rectangle(p, params_);
  return r ? r->solid_angle : 0.0;
}

std::optional<LightSample> QuadLight::sample(const Vec3f& p, const Vec2f& u) const {
  if (!emits_towards(p)) return std::nullopt;
  LightSample s;
  s.radiance = params_.radiance;
  const auto rect = rectangle_ ? spherical_rectangle(p, params_) : std::nullopt;
  if (rect) {
    const Vec3d to_light = sample_spherical_rectangle(*rect, u);
    const double dist = to_light.norm();
    if (!(dist > 0.0)) return std::nullopt;
    s.wi = (to_light / dist).cast<float>();
    s.dist = static_cast<float>(dist);
    s.pdf = static_cast<float>(1.0 / rect->solid_angle);
    return s;
  }
  const Vec3f q = params_.corner + u.x() * params_.edge_u + u.y() * params_.edge_v;
  const Vec3f d = q - p;
  const float dist2 = d.squaredNorm();
  const float dist = std::sqrt(dist2);
  if (!(dist > 0.0f)) return std::nullopt;
  s.wi = d / dist;
  const float cos_l = std::abs(n_.dot(s.wi));
  if (!(cos_l > 0.0f)) return std::nullopt;
  s.dist = dist;
  s.pdf = dist2 / (area_ * cos_l);
  if (!std::isfinite(s.pdf)) return std::nullopt;
  return s;
}

float QuadLight::pdf(const Vec3f& p, const Vec3f& wi, const Vec3f& on_light, const Vec3f& n_light) const {
  if (!emits_towards(p)) return 0.0f;
  const double sr = spherical_solid_angle(p);
  if (sr > 0.0) return static_cast<float>(1.0 / sr);
  const float cos_l = std::abs(n_light.dot(wi));
  if (!(cos_l > 0.0f)) return 0.0f;
  const float pdf = (on_light - p).squaredNorm() / (area_ * cos_l);
  return std::isfinite(pdf) ? pdf : 0.0f;
}

Spectrum QuadLight::radiance(const Vec3f& wi, const Vec3f& n) const {
  return (params_.two_sided || n.dot(wi) < 0.0f) ? params_.radiance : Spectrum::Zero();
}

float QuadLight::power(float) const {
  // Lambertian emitter: pi L per unit area and side.
  return luminance(params_.radiance) * area_ * kPi * (params_.two_sided ? 2.0f : 1.0f);
}

}  // namespace pbls::render
