// OpenColorIO display transforms and 8-bit PNG output (color.h, image.h).
#include "render/imaging/color.h"
#include "render/imaging/image.h"
#include "test_util.h"

#include "pbls/base/error.h"

#include <OpenImageIO/imageio.h>
#include <doctest/doctest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

using namespace pbls;
using namespace pbls::render;

namespace {

// A one-row image of grey values.
Image greys(const std::vector<float>& v) {
  Image im(int(v.size()), 1, 3);
  for (size_t i = 0; i < v.size(); ++i)
    for (int c = 0; c < 3; ++c) im.pixel(int(i), 0)[c] = v[i];
  return im;
}

// The red channel's 8-bit code values of a PNG, read raw (no decoding).
std::vector<int> png_values(const std::string& path) {
  auto in = OIIO::ImageInput::open(path);
  REQUIRE(in);
  const OIIO::ImageSpec spec = in->spec();
  REQUIRE(spec.format == OIIO::TypeDesc::UINT8);
  REQUIRE(spec.nchannels == 3);
  std::vector<unsigned char> px(size_t(spec.width) * size_t(spec.height) * 3);
  REQUIRE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, px.data()));
  std::vector<int> v;
  for (size_t i = 0; i < px.size(); i += 3) {
    CHECK(px[i] == px[i + 1]);  // grey in, grey out
    CHECK(px[i] == px[i + 2]);
    v.push_back(px[i]);
  }
  return v;
}

std::vector<int> through_png(const test::TempDir& dir, const std::vector<float>& v, const DisplaySettings& s) {
  const std::string path = dir.file("out.png");
  write_display_png(path, greys(v), s);
  return png_values(path);
}

// Scoped $OCIO, restored afterwards.
class ScopedOcioEnv {
 public:
  explicit ScopedOcioEnv(const char* value) {
    if (const char* old = std::getenv("OCIO")) old_ = old, had_ = true;
    if (value)
      ::setenv("OCIO", value, 1);
    else
      ::unsetenv("OCIO");
  }
  ~ScopedOcioEnv() {
    if (had_)
      ::setenv("OCIO", old_.c_str(), 1);
    else
      ::unsetenv("OCIO");
  }

 private:
  std::string old_;
  bool had_ = false;
};

// A config whose sRGB/Standard view is a plain 2x gain with no encoding:
// 0.18 becomes 0.36, code value 92, where the shipped Standard gives 118.
const char* kTestConfig = R"(ocio_profile_version: 2
roles:
  default: linear
  scene_linear: linear
file_rules:
  - !<Rule> {name: Default, colorspace: default}
displays:
  sRGB:
    - !<View> {name: Standard, colorspace: gain2}
colorspaces:
  - !<ColorSpace>
    name: linear
  - !<ColorSpace>
    name: gain2
    from_scene_reference: !<MatrixTransform> {matrix: [2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 1]}
)";

}  // namespace

TEST_CASE("Standard view: the sRGB encoding of known linear values, and exposure in stops") {
  SUBCASE("known linear values") {
    ScopedOcioEnv env(nullptr);
    test::TempDir dir("standard");
    // sRGB OETF: 0.18 -> 0.4613 -> 117.6; 0.5 -> 187.5; 0.0031308 (the
    // linear segment's end) -> 10.3; at most half a code of rounding.
    const auto v = through_png(dir, {0.0f, 0.0031308f, 0.18f, 0.5f, 1.0f, 16.0f, -1.0f}, {});
    CHECK(v[0] == 0);
    CHECK(v[1] == 10);
    CHECK(v[2] == 118);
    CHECK(v[3] == 188);
    CHECK(v[4] == 255);
    CHECK(v[5] == 255);  // clipped: no tone curve
    CHECK(v[6] == 0);
  }
  SUBCASE("exposure is applied once, in stops, in scene-linear") {
    ScopedOcioEnv env(nullptr);
    test::TempDir dir("exposure");
    DisplaySettings s;
    s.exposure = 1.0f;
    // 0.09 * 2 = 0.18 -> 118; 0.25 * 2 = 0.5 -> 188.
    auto v = through_png(dir, {0.09f, 0.25f}, s);
    CHECK(v[0] == 118);
    CHECK(v[1] == 188);
    s.exposure = -2.0f;
    v = through_png(dir, {0.72f}, s);
    CHECK(v[0] == 118);
    s.exposure = std::numeric_limits<float>::quiet_NaN();
    CHECK_THROWS_AS(DisplayProcessor{s}, Error);
  }
}

TEST_CASE("Filmic view: an ACES SDR curve, monotonic, darker mid grey, rolled-off highlights") {
  ScopedOcioEnv env(nullptr);
  test::TempDir dir("filmic");
  DisplaySettings s;
  s.view = "Filmic";
  std::vector<float> ramp;
  for (int i = 0; i <= 60; ++i) ramp.push_back(i == 0 ? 0.0f : std::pow(2.0f, -10.0f + 0.25f * float(i)));  // to 2^5
  const auto v = through_png(dir, ramp, s);
  for (size_t i = 1; i < v.size(); ++i) CHECK(v[i] >= v[i - 1]);
  const auto at = [&](float x) { return through_png(dir, {x}, s)[0]; };
  // The ACES 1.0 SDR-video rendering puts scene 0.18 near 10% display
  // luminance, below the 18% of a plain encoding (Standard: 118).
  CHECK(at(0.0f) == 0);
  CHECK(at(0.18f) >= 80);
  CHECK(at(0.18f) <= 100);
  // Where Standard already clips (1.0 -> 255), the curve keeps headroom
  // and still separates 1, 2 and 4; white is approached only near 16.
  CHECK(at(1.0f) < 225);
  CHECK(at(2.0f) > at(1.0f) + 10);
  CHECK(at(4.0f) > at(2.0f) + 5);
  CHECK(at(4.0f) < 250);
  CHECK(at(16.0f) >= 250);
  // Saturated colours desaturate toward white at high exposure: a bright
  // pure red gains green and blue (a plain encoding keeps them 0).
  Image red(1, 1, 3);
  red.pixel(0, 0)[0] = 64.0f;
  const Image d = DisplayProcessor(s).apply(red);
  CHECK(d.pixel(0, 0)[0] > 0.9f);
  CHECK(d.pixel(0, 0)[1] > 0.2f);
}

TEST_CASE("the shipped config is compiled in, names its views, and rejects unknown ones") {
  ScopedOcioEnv env(nullptr);
  // The embedded text is the file in the repository (the build regenerates it).
  std::ifstream f(std::string(PBLS_SOURCE_DIR) + "/renderer/imaging/ocio/config.ocio", std::ios::binary);
  std::stringstream text;
  text << f.rdbuf();
  CHECK(text.str() == std::string(shipped_ocio_config()));

  const DisplaySettings s;
  CHECK(DisplayProcessor(s).config_origin() == "the shipped pbls config");
  CHECK(ocio_displays(s) == std::vector<std::string>{"sRGB"});
  CHECK(ocio_views(s, "sRGB") == std::vector<std::string>{"Standard", "Filmic", "Raw"});

  DisplaySettings bad;
  bad.view = "Flimic";
  try {
    DisplayProcessor p(bad);
    FAIL("no error");
  } catch (const Error& e) {
    const std::string m = e.what();
    CHECK(m.find("'Flimic'") != std::string::npos);
    CHECK(m.find("Standard, Filmic, Raw") != std::string::npos);
  }
  bad = {};
  bad.display = "P3";
  try {
    DisplayProcessor p(bad);
    FAIL("no error");
  } catch (const Error& e) {
    CHECK(std::string(e.what()).find("valid displays: sRGB") != std::string::npos);
  }
}

TEST_CASE("$OCIO is honoured, and DisplaySettings::config overrides it") {
  test::TempDir dir("ocio-env");
  const std::string cfg = dir.file("test.ocio");
  std::ofstream(cfg) << kTestConfig;
  {
    ScopedOcioEnv env(cfg.c_str());
    CHECK(through_png(dir, {0.18f}, {})[0] == 92);
    CHECK(DisplayProcessor({}).config_origin().find("$OCIO") != std::string::npos);
    // The test config has no Filmic view: the error lists what it has.
    DisplaySettings s;
    s.view = "Filmic";
    try {
      DisplayProcessor p(s);
      FAIL("no error");
    } catch (const Error& e) {
      CHECK(std::string(e.what()).find("valid views: Standard") != std::string::npos);
    }
  }
  {
    ScopedOcioEnv env(nullptr);
    CHECK(through_png(dir, {0.18f}, {})[0] == 118);
    DisplaySettings s;
    s.config = cfg;
    CHECK(through_png(dir, {0.18f}, s)[0] == 92);
  }
  {
    ScopedOcioEnv env((dir.file("missing.ocio")).c_str());
    try {
      DisplayProcessor p({});
      FAIL("no error");
    } catch (const Error& e) {
      CHECK(std::string(e.what()).find("$OCIO") != std::string::npos);
      CHECK(std::string(e.what()).find("missing.ocio") != std::string::npos);
    }
    // An explicit config wins over a broken $OCIO.
    DisplaySettings s;
    s.config = cfg;
    CHECK_NOTHROW(DisplayProcessor{s});
  }
}

TEST_CASE("write_display_png refuses NaN and non-RGB input") {
  ScopedOcioEnv env(nullptr);
  test::TempDir dir("png-bad");
  Image im = greys({0.1f, 0.2f, 0.3f});
  im.pixel(2, 0)[1] = std::numeric_limits<float>::quiet_NaN();
  try {
    write_display_png(dir.file("nan.png"), im, {});
    FAIL("no error");
  } catch (const Error& e) {
    CHECK(std::string(e.what()).find("(2, 0)") != std::string::npos);
  }
  CHECK_THROWS_AS(write_display_png(dir.file("grey.png"), Image(2, 2, 1), {}), Error);
  CHECK(dir.entries().empty());
}
