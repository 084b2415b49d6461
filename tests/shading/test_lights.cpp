// Area lights, the sun and the constant environment: irradiance against
// analytic answers, sample() against pdf(), chi-square of the directions.
//
// Irradiance tests: E is estimated by the mean of L max(0, n.wi) / pdf over
// n independent light samples; the test passes when the estimate is within
// 4 standard errors (the sample standard deviation / sqrt(n)) of the exact
// value, plus 1e-5 relative for float rounding. 4 sigma fails by chance
// once in 16000 runs of a test.
#include "chi_square.h"
#include "render/shading/lights.h"
#include "render/shading/warp.h"

#include <doctest/doctest.h>

#include <array>
#include <vector>

using namespace pbls::render;
using namespace pbls::render::test;
using pbls::Rng;

namespace {

struct Estimate {
  double mean = 0.0, error = 0.0;
};

Estimate irradiance(const Light& light, const Vec3f& p, const Vec3f& n, int samples = 40000, uint64_t seed = 1) {
  Rng rng(seed);
  double sum = 0.0, sum2 = 0.0;
  for (int i = 0; i < samples; ++i) {
    const float u0 = rng.uniform();
    const auto s = light.sample(p, Vec2f(u0, rng.uniform()));
    double v = 0.0;
    if (s && s->pdf > 0.0f) v = luminance(s->radiance) * std::max(0.0f, n.dot(s->wi)) / s->pdf;
    sum += v;
    sum2 += v * v;
  }
  const double mean = sum / samples;
  return {mean, std::sqrt(std::max(0.0, sum2 / samples - mean * mean) / samples)};
}

void check_estimate(const Estimate& e, double exact, const std::string& what) {
  INFO(what << ": estimate " << e.mean << " +- " << e.error << ", exact " << exact);
  CHECK(std::abs(e.mean - exact) <= 4.0 * e.error + 1e-5 * exact);
}

// Lambert's polygon formula (Lambert 1760; Arvo 1995, "Applications of
// Irradiance Tensors"): the
// irradiance at p with normal n from a polygon of uniform radiance L lying
// wholly above p's horizon is E = L / 2 |sum_i gamma_i n . u_i|, gamma_i the
// angle between the unit vectors to consecutive vertices and u_i their
// normalised cross product.
double polygon_irradiance(double L, const Vec3f& p, const Vec3f& n, const std::vector<Vec3f>& poly) {
  double sum = 0.0;
  for (size_t i = 0; i < poly.size(); ++i) {
    const Eigen::Vector3d a = (poly[i] - p).cast<double>().normalized();
    const Eigen::Vector3d b = (poly[(i + 1) % poly.size()] - p).cast<double>().normalized();
    const double gamma = std::acos(std::clamp(a.dot(b), -1.0, 1.0));
    sum += gamma * n.cast<double>().dot(a.cross(b).normalized());
  }
  return 0.5 * L * std::abs(sum);
}

// Solid angle of a triangle seen from the origin (Van Oosterom and Strackee
// 1983): tan(Omega / 2) = |a.(b x c)| / (abc + (a.b) c + (a.c) b + (b.c) a).
double triangle_solid_angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const double la = a.norm(), lb = b.norm(), lc = c.norm();
  const double num = std::abs(a.dot(b.cross(c)));
  const double den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
  return 2.0 * std::atan2(num, den);
}

std::vector<Vec3f> quad_vertices(const QuadLightParams& q) {
  return {q.corner, q.corner + q.edge_u, q.corner + q.edge_u + q.edge_v, q.corner + q.edge_v};
}

// (s, t) with p = corner + s edge_u + t edge_v for p in the quad's plane.
Vec2f quad_coordinates(const QuadLightParams& q, const Vec3f& p) {
  Eigen::Matrix2d g;
  const Eigen::Vector3d u = q.edge_u.cast<double>(), v = q.edge_v.cast<double>(), d = (p - q.corner).cast<double>();
  g << u.dot(u), u.dot(v), u.dot(v), v.dot(v);
  const Eigen::Vector2d st = g.inverse() * Eigen::Vector2d(u.dot(d), v.dot(d));
  return st.cast<float>();
}

}  // namespace

TEST_CASE("sphere light: irradiance E = pi L sin^2(alpha) cos(beta)") {
  const float L = 3.0f;
  const SphereLight light({Vec3f(1, 2, 3), 0.5f, Spectrum::Constant(L)});
  for (float d : {0.6f, 1.5f, 4.0f, 300.0f}) {
    const Vec3f dir = Vec3f(0.3f, -0.5f, 0.8f).normalized();
    const Vec3f p = Vec3f(1, 2, 3) - d * dir;
    const double sin2 = (0.5 / d) * (0.5 / d);
    const double alpha = std::asin(std::sqrt(sin2));
    // Normal tilted by beta from the centre direction, with the cap still
    // wholly above the horizon (alpha + beta < pi / 2).
    for (double beta : {0.0, 0.5 * (M_PI / 2 - alpha)}) {
      const Frame f(dir);
      const Vec3f n = f.to_world(Vec3f(float(std::sin(beta)), 0.0f, float(std::cos(beta))));
      check_estimate(irradiance(light, p, n), M_PI * L * sin2 * std::cos(beta),
                     "d = " + std::to_string(d) + ", beta = " + std::to_string(beta));
    }
  }
  // Inside a two-sided sphere every direction sees L: E = pi L.
  const SphereLight inside({Vec3f::Zero(), 2.0f, Spectrum::Constant(L), true});
  check_estimate(irradiance(inside, Vec3f(0.5f, -0.7f, 0.2f), Vec3f(0, 0.6f, 0.8f)), M_PI * L, "inside");
  // A one-sided sphere does not light its inside.
  const SphereLight one_sided({Vec3f::Zero(), 2.0f, Spectrum::Constant(L)});
  CHECK(!one_sided.sample(Vec3f(0.5f, 0, 0), Vec2f(0.3f, 0.3f)));
}

TEST_CASE("sphere light: samples lie on the visible cap and pdf() agrees") {
  const Vec3f c(0, 0, 5);
  const float r = 1.0f;
  for (bool two_sided : {false, true}) {
    const SphereLight light({c, r, Spectrum::Ones(), two_sided});
    Rng rng(2);
    for (const Vec3f& p : {Vec3f(0, 0, 0), Vec3f(0.2f, 0.1f, 3.9f), Vec3f(0.3f, 0.2f, 5.1f)}) {
      const bool inside = (p - c).norm() < r;
      for (int i = 0; i < 2000; ++i) {
        const auto s = light.sample(p, Vec2f(rng.uniform(), rng.uniform()));
        if (inside && !two_sided) {
          CHECK(!s);
          continue;
        }
        REQUIRE(s);
        const Vec3f q = p + s->dist * s->wi;
        const Vec3f n = (q - c).normalized();
        CHECK((q - c).norm() == doctest::Approx(r).epsilon(1e-4));
        CHECK(s->wi.norm() == doctest::Approx(1.0f).epsilon(1e-6));
        CHECK(s->pdf == doctest::Approx(light.pdf(p, s->wi, q, n)).epsilon(1e-5));
        // From outside the sampled point faces p: nearest intersection.
        if (!inside) CHECK(n.dot(s->wi) <= 1e-4f);
        CHECK(!is_black(light.radiance(s->wi, n)));
      }
    }
  }
}

TEST_CASE("quad light: solid angle, and irradiance against Lambert's polygon formula") {
  const float L = 2.0f;
  // A rectangle facing down (-z) at height 2, and a slanted parallelogram.
  QuadLightParams rect{Vec3f(-1, -0.5f, 2), Vec3f(0, 1, 0), Vec3f(2, 0, 0), Spectrum::Constant(L)};
  QuadLightParams slanted{Vec3f(-1, -0.5f, 2), Vec3f(0.2f, 1, 0.1f), Vec3f(1.5f, 0.4f, 0.3f), Spectrum::Constant(L)};
  REQUIRE(QuadLight(rect).normal().z() < 0.0f);
  REQUIRE(QuadLight(slanted).normal().z() < 0.0f);
  const std::vector<std::pair<Vec3f, Vec3f>> points = {
      {Vec3f(0, 0, 0), Vec3f(0, 0, 1)},
      {Vec3f(0.3f, -0.2f, 1.8f), Vec3f(0, 0, 1)},
      {Vec3f(-3, 1, 0.5f), Vec3f(0.5f, 0, 0.866f)},
      {Vec3f(0.5f, 0.2f, 1.999f), Vec3f(0, 0, 1)},
  };
  for (const bool is_rect : {true, false}) {
    const QuadLightParams& params = is_rect ? rect : slanted;
    const QuadLight light(params);
    for (const auto& [p, n] : points) {
      const std::vector<Vec3f> poly = quad_vertices(params);
      const std::string what = std::string(is_rect ? "rectangle" : "parallelogram") + " at " +
                               std::to_string(p.x()) + "," + std::to_string(p.y()) + "," + std::to_string(p.z());
      check_estimate(irradiance(light, p, n), polygon_irradiance(L, p, n, poly), what);
      const double sr = light.spherical_solid_angle(p);
      if (is_rect) {
        const Eigen::Vector3d a = (poly[0] - p).cast<double>(), b = (poly[1] - p).cast<double>(),
                              c = (poly[2] - p).cast<double>(), d = (poly[3] - p).cast<double>();
        INFO(what);
        CHECK(sr == doctest::Approx(triangle_solid_angle(a, b, c) + triangle_solid_angle(a, c, d)).epsilon(1e-6));
      } else {
        CHECK(sr == 0.0);
      }
    }
  }
  // Far away (< 1e-6 sr) the rectangle falls back to area sampling; the
  // estimate is still right.
  const QuadLightParams far{Vec3f(0, 0, 2000), Vec3f(1, 0, 0), Vec3f(0, 1, 0), Spectrum::Constant(L), true};
  const QuadLight small(far);
  CHECK(small.spherical_solid_angle(Vec3f::Zero()) == 0.0);
  const Vec3f p(0.5f, 0.5f, 0), n(0, 0, 1);
  check_estimate(irradiance(small, p, n), polygon_irradiance(L, p, n, quad_vertices(far)), "far rectangle");
}

TEST_CASE("quad light: one-sided emission, two-sided option, samples on the quad, pdf() agrees") {
  const QuadLightParams front{Vec3f(0, 0, 1), Vec3f(1, 0, 0), Vec3f(0, 1, 0), Spectrum::Ones()};
  const QuadLight one(front);
  CHECK(one.normal().z() == doctest::Approx(1.0f));
  // Below the quad (behind it): nothing.
  CHECK(!one.sample(Vec3f(0.5f, 0.5f, 0), Vec2f(0.5f, 0.5f)));
  CHECK(one.pdf(Vec3f(0.5f, 0.5f, 0), Vec3f(0, 0, 1), Vec3f(0.5f, 0.5f, 1), Vec3f(0, 0, 1)) == 0.0f);
  CHECK(is_black(one.radiance(Vec3f(0, 0, 1), Vec3f(0, 0, 1))));
  CHECK(!is_black(one.radiance(Vec3f(0, 0, -1), Vec3f(0, 0, 1))));
  QuadLightParams both = front;
  both.two_sided = true;
  const QuadLight two(both);
  check_estimate(irradiance(two, Vec3f(0.2f, 0.3f, 0), Vec3f(0, 0, 1)),
                 polygon_irradiance(1.0, Vec3f(0.2f, 0.3f, 0), Vec3f(0, 0, 1), quad_vertices(front)), "two-sided");
  CHECK(two.power(1.0f) == doctest::Approx(2.0f * one.power(1.0f)));
  CHECK(one.power(1.0f) == doctest::Approx(kPi * luminance(Spectrum::Ones())));

  Rng rng(8);
  for (const QuadLightParams& q : {both, QuadLightParams{Vec3f(0, 0, 1), Vec3f(1, 0.3f, 0), Vec3f(0, 1, 0.2f),
                                                         Spectrum::Ones(), true}}) {
    const QuadLight light(q);
    for (int i = 0; i < 3000; ++i) {
      const Vec3f p(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-1, 3));
      const auto s = light.sample(p, Vec2f(rng.uniform(), rng.uniform()));
      if (!s) continue;
      const Vec3f x = p + s->dist * s->wi;
      const Vec2f st = quad_coordinates(q, x);
      CHECK(st.x() >= -1e-3f);
      CHECK(st.x() <= 1.0f + 1e-3f);
      CHECK(st.y() >= -1e-3f);
      CHECK(st.y() <= 1.0f + 1e-3f);
      CHECK(std::abs((x - q.corner).dot(light.normal())) < 1e-4f * (1.0f + s->dist));
      CHECK(s->pdf == doctest::Approx(light.pdf(p, s->wi, x, light.normal())).epsilon(1e-4));
    }
  }
}

TEST_CASE("chi-square: sphere light directions fill the visible cap uniformly") {
  const Vec3f c(0.5f, 0.2f, 3.0f);
  const float r = 0.8f;
  const SphereLight light({c, r, Spectrum::Ones()});
  uint64_t seed = 200;
  for (const Vec3f& p : {Vec3f(0, 0, 0), Vec3f(0.4f, 0.2f, 2.0f)}) {
    const Vec3f axis = (c - p).normalized();
    const Frame f(axis);
    const double d = (c - p).norm();
    const double cos_max = std::sqrt(1.0 - (r / d) * (r / d));
    Chi2Setup s;
    s.x0 = cos_max;
    s.x1 = 1.0;
    s.y1 = 2.0 * M_PI;
    s.seed = ++seed;
    // pdf() is evaluated at the point each direction hits.
    s.density = [&](double z, double phi) {
      const Vec3f w = f.to_world(spherical(std::acos(z), phi));
      const float b = (p - c).dot(w), disc = b * b - ((p - c).squaredNorm() - r * r);
      const float t = -b - std::sqrt(std::max(0.0f, disc));
      const Vec3f q = p + t * w;
      return light.pdf(p, w, q, (q - c).normalized());
    };
    const Chi2Result res = chi2_test(s, [&](Rng& rng) {
      const float u0 = rng.uniform();
      const auto ls = light.sample(p, Vec2f(u0, rng.uniform()));
      if (!ls) return Draw::miss();
      const Vec3f l = f.to_local(ls->wi);
      const double phi = std::atan2(l.y(), l.x());
      return Draw::point(l.z(), phi < 0 ? phi + 2 * M_PI : phi);
    });
    INFO(res.summary);
    CHECK(res.integral == doctest::Approx(1.0).epsilon(1e-5));
    CHECK(res.p_value > chi2_significance());
  }
}

TEST_CASE("chi-square: quad light sampling, by solid angle and by area") {
  const std::array<QuadLightParams, 2> quads = {
      QuadLightParams{Vec3f(-1, -0.5f, 2), Vec3f(0, 1, 0), Vec3f(2, 0, 0), Spectrum::Ones()},
      QuadLightParams{Vec3f(-1, -0.5f, 2), Vec3f(0.2f, 1, 0.1f), Vec3f(1.5f, 0.4f, 0.3f), Spectrum::Ones()}};
  uint64_t seed = 300;
  for (const QuadLightParams& q : quads) {
    const QuadLight light(q);
    for (const Vec3f& p : {Vec3f(0.1f, 0.0f, 0.0f), Vec3f(-1.5f, 1.0f, 1.7f)}) {
      // Histogram over the quad's (s, t); the density of the hit point is
      // pdf(omega) times dOmega / dA dA / (ds dt) = pdf cos_l / d^2 * area.
      Chi2Setup s;
      s.seed = ++seed;
      s.density = [&](double u, double v) {
        const Vec3f x = q.corner + float(u) * q.edge_u + float(v) * q.edge_v;
        const Vec3f d = x - p;
        const Vec3f w = d.normalized();
        return light.pdf(p, w, x, light.normal()) * std::abs(light.normal().dot(w)) / d.squaredNorm() *
               light.area();
      };
      const Chi2Result res = chi2_test(s, [&](Rng& rng) {
        const float u0 = rng.uniform();
        const auto ls = light.sample(p, Vec2f(u0, rng.uniform()));
        if (!ls) return Draw::miss();
        const Vec2f st = quad_coordinates(q, p + ls->dist * ls->wi);
        return Draw::point(st.x(), st.y());
      });
      INFO(res.summary);
      CHECK(res.integral == doctest::Approx(1.0).epsilon(1e-4));
      CHECK(res.p_value > chi2_significance());
    }
  }
}

TEST_CASE("sun: delta and finite disk, irradiance in W/m^2 on a facing surface") {
  const Vec3f dir = Vec3f(0.2f, 1.0f, 0.3f).normalized();
  const SunLight delta({dir, Spectrum(3, 2, 1), 0.0f});
  CHECK(delta.is_delta());
  CHECK(delta.is_environment());
  const auto s = delta.sample(Vec3f::Zero(), Vec2f(0.3f, 0.7f));
  REQUIRE(s);
  CHECK(s->delta);
  CHECK(s->pdf == 1.0f);
  CHECK(s->dist == kInf);
  CHECK((s->wi - dir).norm() < 1e-6f);
  CHECK((s->radiance - Spectrum(3, 2, 1)).abs().maxCoeff() < 1e-6f);
  CHECK(is_black(delta.radiance(dir, Vec3f::Zero())));

  for (float deg : {0.2665f, 10.0f}) {
    const SunLight sun({dir, Spectrum::Constant(5.0f), deg});
    CHECK(!sun.is_delta());
    const Frame f(dir);
    const double theta_s = deg * M_PI / 180.0;
    for (double beta : {0.0, 0.8}) {
      const Vec3f n = f.to_world(Vec3f(float(std::sin(beta)), 0, float(std::cos(beta))));
      // A uniform disk fully above the horizon: E = pi L sin^2 cos(beta) =
      // E_facing cos(beta).
      check_estimate(irradiance(sun, Vec3f::Zero(), n), 5.0 * luminance(Spectrum::Ones()) * std::cos(beta),
                     "sun " + std::to_string(deg) + " deg, beta " + std::to_string(beta));
    }
    Rng rng(5);
    for (int i = 0; i < 1000; ++i) {
      const auto ls = sun.sample(Vec3f::Zero(), Vec2f(rng.uniform(), rng.uniform()));
      REQUIRE(ls);
      CHECK(ls->pdf == doctest::Approx(sun.pdf(Vec3f::Zero(), ls->wi, Vec3f::Zero(), Vec3f::Zero())).epsilon(1e-6));
      CHECK(std::acos(std::min(1.0f, ls->wi.dot(dir))) <= theta_s * 1.01 + 1e-3);
      CHECK(!is_black(sun.radiance(ls->wi, Vec3f::Zero())));
    }
    // Outside the disk: no radiance and no density.
    const Vec3f off = f.to_world(spherical(theta_s * 1.5 + 1e-3, 0.3));
    CHECK(is_black(sun.radiance(off, Vec3f::Zero())));
    CHECK(sun.pdf(Vec3f::Zero(), off, Vec3f::Zero(), Vec3f::Zero()) == 0.0f);
  }
}

TEST_CASE("chi-square: sun disk directions") {
  const Vec3f dir = Vec3f(-0.4f, 0.8f, 0.1f).normalized();
  const SunLight sun({dir, Spectrum::Ones(), 5.0f});
  const Frame f(dir);
  Chi2Setup s;
  s.x0 = std::cos(5.0 * M_PI / 180.0);
  s.y1 = 2.0 * M_PI;
  s.seed = 400;
  s.density = [&](double z, double phi) {
    return sun.pdf(Vec3f::Zero(), f.to_world(spherical(std::acos(z), phi)), Vec3f::Zero(), Vec3f::Zero());
  };
  const Chi2Result res = chi2_test(s, [&](Rng& rng) {
    const float u0 = rng.uniform();
    const auto ls = sun.sample(Vec3f::Zero(), Vec2f(u0, rng.uniform()));
    if (!ls) return Draw::miss();
    const Vec3f l = f.to_local(ls->wi);
    const double phi = std::atan2(l.y(), l.x());
    return Draw::point(l.z(), phi < 0 ? phi + 2 * M_PI : phi);
  });
  INFO(res.summary);
  CHECK(res.integral == doctest::Approx(1.0).epsilon(1e-3));
  CHECK(res.p_value > chi2_significance());
}

TEST_CASE("constant environment: E = pi L, uniform sphere sampling") {
  const ConstantEnvironment env(Spectrum::Constant(0.7f));
  CHECK(env.is_environment());
  check_estimate(irradiance(env, Vec3f(1, 2, 3), Vec3f(0, 0.6f, 0.8f)), M_PI * 0.7, "constant environment");
  const Chi2Result r = chi2_sphere(
      [&](Rng& rng) {
        const float u0 = rng.uniform();
        const auto s = env.sample(Vec3f::Zero(), Vec2f(u0, rng.uniform()));
        return s ? std::optional<Vec3f>(s->wi) : std::nullopt;
      },
      [&](const Vec3f& w) { return env.pdf(Vec3f::Zero(), w, Vec3f::Zero(), Vec3f::Zero()); }, Frame(), 20, 40,
      200000, 500);
  INFO(r.summary);
  CHECK(r.p_value > chi2_significance());
  CHECK(env.power(2.0f) == doctest::Approx(0.7f * 4.0f * kPi * kPi * 4.0f));
}
