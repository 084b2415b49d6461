// The lat-long environment map: mapping convention, lookups, importance
// sampling against pdf(), rotation, loading through OpenImageIO and its
// errors.
#include "chi_square.h"
#include "pbls/base/error.h"
#include "render/shading/lights.h"

#include <OpenImageIO/imageio.h>
#include <doctest/doctest.h>

#include <Eigen/Geometry>

#include <filesystem>
#include <fstream>

using namespace pbls::render;
using namespace pbls::render::test;
using doctest::Contains;
using pbls::Rng;

namespace {

// A 16 x 8 map with a bright spot, a gradient, a coloured texel and a
// black row, so that the distribution is far from uniform.
EnvironmentMap test_map(const Mat3f& rotation = Mat3f::Identity(), int w = 16, int h = 8) {
  std::vector<Spectrum> t(static_cast<size_t>(w) * h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      t[y * w + x] = Spectrum::Constant(0.1f + 0.05f * x + 0.02f * y);
    }
  }
  for (int x = 0; x < w; ++x) t[5 * w + x] = Spectrum::Zero();
  t[2 * w + 11] = Spectrum::Constant(40.0f);
  t[6 * w + 3] = Spectrum(0.0f, 0.0f, 3.0f);
  return EnvironmentMap(w, h, t, 1.0f, rotation);
}

std::string temp_path(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(PBLS_BINARY_DIR) / "test_shading_files";
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

void write_image(const std::string& path, int w, int h, int nch, const std::vector<float>& px) {
  auto out = OIIO::ImageOutput::create(path);
  REQUIRE(out);
  REQUIRE(out->open(path, OIIO::ImageSpec(w, h, nch, OIIO::TypeDesc::FLOAT)));
  REQUIRE(out->write_image(OIIO::TypeDesc::FLOAT, px.data()));
  REQUIRE(out->close());
}

}  // namespace

TEST_CASE("environment map: +y up, u = 0.5 looks along -z, u grows towards +x") {
  const EnvironmentMap map = test_map();
  CHECK((map.direction(Vec2f(0.5f, 0.5f)) - Vec3f(0, 0, -1)).norm() < 1e-6f);
  CHECK((map.direction(Vec2f(0.75f, 0.5f)) - Vec3f(1, 0, 0)).norm() < 1e-6f);
  CHECK((map.direction(Vec2f(0.25f, 0.5f)) - Vec3f(-1, 0, 0)).norm() < 1e-6f);
  CHECK((map.direction(Vec2f(0.0f, 0.5f)) - Vec3f(0, 0, 1)).norm() < 1e-6f);
  CHECK((map.direction(Vec2f(0.3f, 0.0f)) - Vec3f(0, 1, 0)).norm() < 1e-6f);
  Rng rng(1);
  for (int i = 0; i < 1000; ++i) {
    const Vec2f uv(rng.uniform(), rng.uniform(0.01f, 0.99f));
    CHECK((map.uv(map.direction(uv)) - uv).norm() < 1e-5f);
  }
  // Nearest-texel lookups: the texel's centre direction returns it.
  CHECK(map.radiance(map.direction(Vec2f((11 + 0.5f) / 16, (2 + 0.5f) / 8)), Vec3f::Zero())[0] == 40.0f);
  CHECK(map.radiance(map.direction(Vec2f((3 + 0.5f) / 16, (6 + 0.5f) / 8)), Vec3f::Zero())[2] == 3.0f);
}

TEST_CASE("chi-square: environment map importance sampling against pdf()") {
  const Eigen::AngleAxisf rot(0.7f, Vec3f(0.3f, 1.0f, -0.2f).normalized());
  uint64_t seed = 600;
  for (const Mat3f& r : {Mat3f(Mat3f::Identity()), Mat3f(rot.toRotationMatrix())}) {
    const EnvironmentMap map = test_map(r);
    // Histogram over the map's (u, v), one cell per texel: the density per
    // du dv is pdf(omega) 2 pi^2 sin(theta).
    Chi2Setup s;
    s.nx = 16;
    s.ny = 8;
    s.seed = ++seed;
    s.density = [&](double u, double v) {
      return map.pdf(map.direction(Vec2f(float(u), float(v)))) * 2.0 * M_PI * M_PI * std::sin(M_PI * v);
    };
    const Chi2Result res = chi2_test(s, [&](Rng& rng) {
      const float u0 = rng.uniform();
      const auto ls = map.sample(Vec3f::Zero(), Vec2f(u0, rng.uniform()));
      if (!ls) return Draw::miss();
      const Vec2f uv = map.uv(ls->wi);
      return Draw::point(uv.x(), uv.y());
    });
    INFO(res.summary);
    CHECK(res.integral == doctest::Approx(1.0).epsilon(1e-4));
    CHECK(!res.support_violation);
    CHECK(res.p_value > chi2_significance());
  }
}

TEST_CASE("environment map: sample() agrees with pdf() and radiance(), integral and power") {
  const Eigen::AngleAxisf rot(-1.1f, Vec3f(0.0f, 0.2f, 1.0f).normalized());
  const EnvironmentMap map = test_map(rot.toRotationMatrix());
  const EnvironmentMap plain = test_map();
  // Exact integral of the luminance over the sphere: texel solid angles
  // 2 pi / w (cos theta0 - cos theta1).
  double exact = 0.0;
  for (int y = 0; y < 8; ++y) {
    for (int x = 0; x < 16; ++x) {
      const Vec2f c((x + 0.5f) / 16, (y + 0.5f) / 8);
      exact += luminance(plain.radiance(plain.direction(c), Vec3f::Zero())) * 2.0 * M_PI / 16 *
               (std::cos(M_PI * y / 8) - std::cos(M_PI * (y + 1) / 8));
    }
  }
  Rng rng(3);
  double sum = 0.0, sum2 = 0.0;
  constexpr int n = 100000;
  for (int i = 0; i < n; ++i) {
    const auto s = map.sample(Vec3f::Zero(), Vec2f(rng.uniform(), rng.uniform()));
    REQUIRE(s);
    CHECK(s->pdf == map.pdf(s->wi));
    CHECK((s->radiance == map.radiance(s->wi, Vec3f::Zero())).all());
    CHECK(!is_black(s->radiance));
    CHECK(s->dist == kInf);
    const double v = luminance(s->radiance) / s->pdf;
    sum += v;
    sum2 += v * v;
  }
  const double mean = sum / n, err = std::sqrt((sum2 / n - mean * mean) / n);
  INFO("integral " << mean << " +- " << err << ", exact " << exact);
  CHECK(std::abs(mean - exact) < 4.0 * err + 1e-5 * exact);
  CHECK(map.power(2.0f) == doctest::Approx(kPi * 4.0 * exact).epsilon(1e-4));
  // Rotation: the rotated map seen along R d is the plain map along d.
  for (int i = 0; i < 1000; ++i) {
    const Vec3f d = spherical(std::acos(rng.uniform(-1, 1)), 2 * M_PI * rng.uniform());
    const Vec3f rd = rot.toRotationMatrix() * d;
    CHECK((map.radiance(rd, Vec3f::Zero()) - plain.radiance(d, Vec3f::Zero())).abs().maxCoeff() < 1e-6f);
    CHECK(map.pdf(rd) == doctest::Approx(plain.pdf(d)).epsilon(1e-4));
  }
  // A black map samples nothing.
  const EnvironmentMap black(4, 2, std::vector<Spectrum>(8, Spectrum::Zero()));
  CHECK(!black.sample(Vec3f::Zero(), Vec2f(0.5f, 0.5f)));
  CHECK(black.pdf(Vec3f(0, 1, 0)) == 0.0f);
  CHECK(black.power(1.0f) == 0.0f);
}

TEST_CASE("environment map: loads EXR files with OpenImageIO (RGBA and grey), scale applies") {
  const int w = 8, h = 4;
  std::vector<float> rgba(static_cast<size_t>(w) * h * 4), grey(static_cast<size_t>(w) * h);
  for (int i = 0; i < w * h; ++i) {
    rgba[4 * i + 0] = 0.5f + i;
    rgba[4 * i + 1] = 0.25f * i;
    rgba[4 * i + 2] = 2.0f;
    rgba[4 * i + 3] = 1.0f;
    grey[i] = 0.125f * i;
  }
  const std::string p4 = temp_path("env_rgba.exr"), p1 = temp_path("env_grey.exr");
  write_image(p4, w, h, 4, rgba);
  write_image(p1, w, h, 1, grey);
  const EnvironmentMap m4({p4, 2.0f, Mat3f::Identity()});
  const EnvironmentMap m1({p1, 1.0f, Mat3f::Identity()});
  CHECK(m4.width() == w);
  CHECK(m4.height() == h);
  for (int i = 0; i < w * h; ++i) {
    const Vec2f c(((i % w) + 0.5f) / w, ((i / w) + 0.5f) / h);
    const Spectrum a = m4.radiance(m4.direction(c), Vec3f::Zero());
    CHECK(a[0] == doctest::Approx(2.0f * rgba[4 * i]));
    CHECK(a[1] == doctest::Approx(2.0f * rgba[4 * i + 1]));
    CHECK(a[2] == doctest::Approx(4.0f));
    const Spectrum g = m1.radiance(m1.direction(c), Vec3f::Zero());
    CHECK(g[0] == doctest::Approx(grey[i]));
    CHECK(g[2] == doctest::Approx(grey[i]));
  }
}

TEST_CASE("environment map: missing, unreadable or non-finite files fail naming the path") {
  const std::string missing = temp_path("no_such_map.exr");
  std::filesystem::remove(missing);
  CHECK_THROWS_WITH_AS(EnvironmentMap({missing}), doctest::Contains(("\"" + missing + "\": cannot open").c_str()),
                       pbls::Error);
  const std::string garbage = temp_path("garbage.exr");
  std::ofstream(garbage) << "this is not an image";
  CHECK_THROWS_WITH_AS(EnvironmentMap({garbage}), doctest::Contains(garbage.c_str()), pbls::Error);
  const std::string nan_file = temp_path("nan.exr");
  std::vector<float> px(4 * 2 * 3, 1.0f);
  px[3 * 5 + 1] = std::nanf("");
  write_image(nan_file, 4, 2, 3, px);
  CHECK_THROWS_WITH_AS(EnvironmentMap({nan_file}), doctest::Contains("pixel (1, 1) is not finite"), pbls::Error);
  CHECK_THROWS_WITH_AS(EnvironmentMap(4, 2, std::vector<Spectrum>(7)), doctest::Contains("do not fill 4 x 2"),
                       pbls::Error);
}

TEST_CASE("environment map rejects bad parameters") {
  const std::vector<Spectrum> t(8, Spectrum::Ones());
  CHECK_THROWS_WITH_AS(EnvironmentMap(4, 2, t, -1.0f), "environment map: scale must be finite and >= 0, got -1",
                       pbls::Error);
  CHECK_THROWS_WITH_AS(EnvironmentMap(4, 2, t, 1.0f, Mat3f::Identity() * 2.0f),
                       Contains("environment map: to_world must be a rotation"), pbls::Error);
  Mat3f mirror = Mat3f::Identity();
  mirror(0, 0) = -1.0f;
  CHECK_THROWS_WITH_AS(EnvironmentMap(4, 2, t, 1.0f, mirror), Contains("to_world must be a rotation"), pbls::Error);
}
