// The noise-aware image comparison (image_diff.h).
#include "render/imaging/image_diff.h"
#include "test_util.h"

#include "pbls/base/error.h"

#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <numbers>

using namespace pbls;
using namespace pbls::render;

namespace {

RenderLayers scaled(const RenderLayers& l, float k) {
  RenderLayers s = l;
  for (float& v : s.color.data()) v *= k;
  for (float& v : s.variance.data()) v *= k * k;
  return s;
}

// A render from n samples per pixel of N(mean, sigma^2): the colour is the
// sample mean and the variance layer the sample variance over n (what a
// renderer stores), so the variance is itself a noisy estimate.
RenderLayers sampled(const Image& mean, float sigma, int n, unsigned long long seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, sigma);
  RenderLayers l;
  l.color = Image(mean.width(), mean.height(), 3);
  l.variance = Image(mean.width(), mean.height(), 3);
  for (size_t i = 0; i < mean.data().size(); ++i) {
    double s = 0, s2 = 0;
    for (int k = 0; k < n; ++k) {
      const double x = mean.data()[i] + g(rng);
      s += x;
      s2 += x * x;
    }
    const double m = s / n;
    l.color.data()[i] = float(m);
    l.variance.data()[i] = float((s2 - n * m * m) / (n - 1) / n);
  }
  l.metadata["spp"] = std::to_string(n);
  return l;
}

}  // namespace

TEST_CASE("Z-test: independent noisy renders of one image pass, 5% brighter fails") {
  // Relative noise ~0.4% per pixel (sigma 0.002 on values 0.1..0.9): a
  // converged render. The 1.05 scale then moves each pixel by 2.5% of its
  // value, z ~ 0.025 * 0.5 / 0.0028 ~ 4.4 on average and up to 8.
  const Image mean = test::pattern(256, 256);
  for (unsigned long long seed : {1ull, 2ull, 3ull, 4ull}) {
    CAPTURE(seed);
    const RenderLayers a = test::noisy(mean, 0.002f, 2 * seed);
    const RenderLayers b = test::noisy(mean, 0.002f, 2 * seed + 1);
    const DiffResult same = compare_images(a, b);
    CHECK(same.method == DiffMethod::ZTest);
    CHECK(same.fallback.empty());
    CHECK(same.pass);
    CHECK(same.failing_pixels == 0);
    CHECK(same.max_z < 5.8);  // the Sidak threshold here is 5.45
    CHECK(same.mean_abs_error ==
          doctest::Approx(0.002 * std::sqrt(2.0) * std::sqrt(2.0 / std::numbers::pi)).epsilon(0.02));
    const DiffResult brighter = compare_images(scaled(a, 1.05f), b);
    CHECK(!brighter.pass);
    CHECK(brighter.failing_pixels > brighter.total_pixels / 10);
    CHECK(brighter.max_z > 6.0);
  }
}

TEST_CASE("Z-test: the false-failure rate over many seeds is alpha") {
  // With exactly known Gaussian noise the family-wise false-failure rate of
  // the Sidak-corrected test is exactly alpha. alpha = 0.3 over 400 pairs of
  // 32x32 images: expect 120 failures, binomial sd 9.2; accept +-4 sd. The
  // same test without the correction would fail nearly every pair.
  const Image mean = test::pattern(32, 32);
  DiffParams p;
  p.alpha = 0.3;
  int fails = 0, fails_at_001 = 0;
  for (unsigned long long seed = 0; seed < 400; ++seed) {
    const RenderLayers a = test::noisy(mean, 0.01f, 1000 + 2 * seed);
    const RenderLayers b = test::noisy(mean, 0.01f, 1001 + 2 * seed);
    fails += compare_images(a, b, p).pass ? 0 : 1;
    fails_at_001 += compare_images(a, b).pass ? 0 : 1;
  }
  CHECK(fails >= 83);
  CHECK(fails <= 157);
  // alpha 0.01: expect 4 of 400 (P(more than 12) < 1e-4).
  CHECK(fails_at_001 <= 12);
}

TEST_CASE("Z-test with estimated variance: Student-t keeps the rate, the normal reference does not") {
  // 8 samples per pixel: the variance layer is an estimate with 7 degrees
  // of freedom, and z has heavier tails than a normal variable.
  const Image mean = test::pattern(64, 64);
  int fails_t = 0, fails_normal = 0;
  for (unsigned long long seed = 0; seed < 20; ++seed) {
    RenderLayers a = sampled(mean, 0.05f, 8, 500 + 2 * seed);
    RenderLayers b = sampled(mean, 0.05f, 8, 501 + 2 * seed);
    const DiffResult rt = compare_images(a, b);
    CHECK(rt.student_t);
    fails_t += rt.pass ? 0 : 1;
    a.metadata.clear();
    b.metadata.clear();
    const DiffResult rn = compare_images(a, b);
    CHECK(!rn.student_t);
    fails_normal += rn.pass ? 0 : 1;
  }
  INFO("false failures of 20: Student-t " << fails_t << ", normal " << fails_normal);
  // Student-t: expect 0.2 of 20. Normal: most pairs fail.
  CHECK(fails_t <= 2);
  CHECK(fails_normal >= 6);
  // A real 5% change at 8 samples is still found, with fewer pixels.
  const RenderLayers a = sampled(mean, 0.005f, 8, 7);
  const RenderLayers b = sampled(mean, 0.005f, 8, 8);
  CHECK(compare_images(a, b).pass);
  CHECK(!compare_images(scaled(a, 1.05f), b).pass);
  // The parameter overrides the metadata; 1 sample gives no variance.
  DiffParams one;
  one.render_spp = 1;
  CHECK_THROWS_AS(compare_images(a, b, one), Error);
}

TEST_CASE("sample counts: the renderer's key pbls:spp, else spp, the renderer's wins") {
  const Image mean = test::pattern(16, 16);
  RenderLayers a = sampled(mean, 0.05f, 8, 11);
  RenderLayers b = sampled(mean, 0.05f, 8, 12);
  a.metadata.clear();
  b.metadata.clear();
  // What render() stamps (renderer.cpp) and an EXR carries back.
  CHECK(std::string(kSamplesMetadata) == "pbls:spp");
  a.metadata["pbls:spp"] = "8";
  b.metadata["pbls:spp"] = "6";
  DiffResult r = compare_images(a, b);
  CHECK(r.student_t);
  CHECK(r.render_spp == 8);
  CHECK(r.reference_spp == 6);
  // A plain spp (other tools, older renders) is the fallback.
  b.metadata.clear();
  b.metadata["spp"] = "5";
  r = compare_images(a, b);
  CHECK(r.student_t);
  CHECK(r.reference_spp == 5);
  b.metadata["pbls:spp"] = "7";
  CHECK(compare_images(a, b).reference_spp == 7);
  // Only one count known: no Student's t.
  b.metadata.clear();
  CHECK(!compare_images(a, b).student_t);
  // A bad value is named with its key.
  a.metadata["pbls:spp"] = "many";
  CHECK_THROWS_WITH_AS(compare_images(a, b), doctest::Contains("metadata pbls:spp 'many'"), Error);
}

TEST_CASE("Z-test: zero variance passes equal values and rounding, fails a real difference") {
  RenderLayers a, b;
  a.color = Image(16, 16, 3, 0.3f);
  a.variance = Image(16, 16, 3, 0.0f);
  b = a;
  CHECK(compare_images(a, b).pass);
  // One ulp and a half-float rounding (2^-11 relative) of a constant
  // background: within the floor.
  b.color.pixel(3, 4)[1] = std::nextafter(0.3f, 1.0f);
  b.color.pixel(5, 4)[2] = 0.3f * (1.0f + 1.0f / 2048.0f);
  const DiffResult r = compare_images(a, b);
  CHECK(r.pass);
  CHECK(r.max_z < 2.6);
  // A 1% change of a noise-free pixel is real.
  b.color.pixel(7, 7)[0] = 0.303f;
  const DiffResult f = compare_images(a, b);
  CHECK(!f.pass);
  CHECK(f.failing_pixels == 1);
  CHECK(f.status[7 * 16 + 7] == PixelStatus::Fail);
  // Both black, no variance: equal, passes; black against 1e-3: fails.
  RenderLayers k;
  k.color = Image(4, 4, 3, 0.0f);
  k.variance = Image(4, 4, 3, 0.0f);
  RenderLayers k2 = k;
  CHECK(compare_images(k, k2).pass);
  k2.color.pixel(0, 0)[0] = 1e-3f;
  CHECK(!compare_images(k, k2).pass);
}

TEST_CASE("invalid input: NaN and Inf pixels fail, size mismatch and bad layers are errors") {
  SUBCASE("NaN and Inf pixels always fail and are counted separately") {
    const Image mean = test::pattern(64, 64);
    RenderLayers a = test::noisy(mean, 0.01f, 1);
    const RenderLayers b = test::noisy(mean, 0.01f, 2);
    a.color.pixel(10, 20)[1] = std::numeric_limits<float>::quiet_NaN();
    a.color.pixel(11, 20)[0] = std::numeric_limits<float>::infinity();
    const DiffResult r = compare_images(a, b);
    CHECK(!r.pass);
    CHECK(r.nonfinite_pixels == 2);
    CHECK(r.failing_pixels == 2);
    CHECK(std::isfinite(r.mean_abs_error));
    CHECK(std::isfinite(r.max_abs_error));
    CHECK(diff_verdict(r).find(", 2 non-finite") != std::string::npos);
    // Also under the tolerance method, with a generous allowance.
    DiffParams t;
    t.method = DiffMethod::Tolerance;
    t.max_failing_fraction = 0.5;
    CHECK(!compare_images(a, b, t).pass);
    // And a NaN variance in the reference.
    RenderLayers c = test::noisy(mean, 0.01f, 3);
    c.variance.pixel(0, 0)[2] = std::numeric_limits<float>::quiet_NaN();
    CHECK(compare_images(test::noisy(mean, 0.01f, 4), c).nonfinite_pixels == 1);
  }
  SUBCASE("size mismatch and bad layers are clear errors") {
    RenderLayers a, b;
    a.color = Image(320, 240, 3);
    b.color = Image(640, 480, 3);
    try {
      compare_images(a, b);
      FAIL("no error");
    } catch (const Error& e) {
      const std::string m = e.what();
      CHECK(m.find("320x240") != std::string::npos);
      CHECK(m.find("640x480") != std::string::npos);
    }
    b.color = Image(320, 240, 3);
    b.variance = Image(320, 240, 3, 1e-4f);
    b.variance.pixel(5, 6)[0] = -1.0f;
    try {
      compare_images(a, b);
      FAIL("no error");
    } catch (const Error& e) {
      CHECK(std::string(e.what()).find("(5, 6)") != std::string::npos);
    }
    b.variance = Image(10, 10, 3);
    CHECK_THROWS_AS(compare_images(a, b), Error);
    b.variance = {};
    DiffParams z;
    z.method = DiffMethod::ZTest;
    CHECK_THROWS_AS(compare_images(a, b, z), Error);
    DiffParams bad;
    bad.alpha = 1.5;
    CHECK_THROWS_AS(compare_images(a, b, bad), Error);
    b.metadata["spp"] = "many";
    b.variance = Image(320, 240, 3, 1e-4f);
    CHECK_THROWS_AS(compare_images(a, b), Error);
  }
}

TEST_CASE("tolerance method without variance: thresholds and the allowed fraction") {
  RenderLayers a;
  a.color = test::pattern(100, 100);
  RenderLayers b = a;
  DiffResult r = compare_images(a, b);
  CHECK(r.method == DiffMethod::Tolerance);
  CHECK(r.pass);
  CHECK(r.max_abs_error == 0.0);
  // Auto fell back: the verdict says so and names the missing layer.
  CHECK(r.fallback.find("neither image has a variance layer") != std::string::npos);
  CHECK(diff_verdict(r).find("; fell back to a fixed tolerance: neither image has a variance layer (EXR channels "
                             "variance.R") != std::string::npos);
  // Asked for by name, the tolerance is no fallback.
  DiffParams tolerance;
  tolerance.method = DiffMethod::Tolerance;
  CHECK(compare_images(a, b, tolerance).fallback.empty());
  // Within abs 1e-3 + rel 1e-2 everywhere.
  for (float& v : b.color.data()) v *= 1.005f;
  CHECK(compare_images(a, b).pass);
  CHECK(!compare_images(a, scaled(a, 1.05f)).pass);
  // 10 bad pixels of 10000 = the allowed 0.1%; 11 exceed it.
  b = a;
  for (int i = 0; i < 10; ++i) b.color.pixel(i, 3)[0] += 0.5f;
  r = compare_images(a, b);
  CHECK(r.allowed_failures == 10);
  CHECK(r.failing_pixels == 10);
  CHECK(r.pass);
  b.color.pixel(50, 50)[2] -= 0.5f;
  r = compare_images(a, b);
  CHECK(!r.pass);
  CHECK(r.max_abs_error == doctest::Approx(0.5).epsilon(1e-6));
  CHECK(diff_verdict(r).rfind("pbls diff: FAIL 11 of 10000 pixels differ (tolerance abs 0.001 rel 0.01, 10 allowed)",
                              0) == 0);
}

TEST_CASE("verdict line and difference images") {
  test::TempDir dir("diff-images");
  const Image mean = test::pattern(64, 48);
  const RenderLayers a = test::noisy(mean, 0.002f, 11);
  RenderLayers b = test::noisy(mean, 0.002f, 12);
  b.color.pixel(5, 5)[0] += 0.4f;
  b.color.pixel(6, 5)[0] = std::numeric_limits<float>::quiet_NaN();
  const DiffResult r = compare_images(a, b);
  const std::string v = diff_verdict(r);
  CHECK(v.rfind("pbls diff: FAIL 2 of 3072 pixels differ (alpha 0.01, Sidak), mean |err| ", 0) == 0);
  CHECK(v.find(", max |err| 0.4,") != std::string::npos);
  CHECK(v.find(", max z ") != std::string::npos);
  CHECK(v.find(", 1 non-finite") != std::string::npos);
  CHECK(r.max_error_x == 5);
  CHECK(r.max_error_y == 5);
  CHECK(r.max_z_x == 5);

  const Image heat = diff_heatmap(r);
  CHECK(heat.pixel(5, 5)[0] == 1.0f);  // failing: red to yellow
  CHECK(heat.pixel(5, 5)[2] == 0.0f);
  CHECK(heat.pixel(6, 5)[0] == 1.0f);  // non-finite: magenta
  CHECK(heat.pixel(6, 5)[2] == 1.0f);
  CHECK(heat.pixel(20, 20)[0] < 0.5f);  // passing: dim

  write_diff_image(dir.file("d.png"), r);
  const RenderLayers png = read_layers(dir.file("d.png"));
  CHECK(png.color.width() == 64);
  CHECK(png.color.pixel(5, 5)[0] == 1.0f);
  write_diff_image(dir.file("d.exr"), r);
  const RenderLayers exr = read_layers(dir.file("d.exr"));
  CHECK(exr.color.pixel(5, 5)[0] == doctest::Approx(a.color.pixel(5, 5)[0] - b.color.pixel(5, 5)[0]));
  CHECK(exr.metadata.at("verdict") == v);
  CHECK_THROWS_AS(write_diff_image(dir.file("d.tif"), r), Error);
}
