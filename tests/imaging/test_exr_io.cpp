// EXR and PNG reading and writing (image.h).
#include "render/imaging/image.h"
#include "test_util.h"

#include "pbls/base/error.h"

#include <OpenImageIO/imageio.h>
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <random>

using namespace pbls;
using namespace pbls::render;

namespace {

Image random_image(int w, int h, int c, unsigned seed) {
  std::mt19937 rng(seed);
  // Negative, tiny and large values: EXR float must keep them all exactly.
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);
  Image im(w, h, c);
  for (float& v : im.data()) v = u(rng) * std::pow(10.0f, float(int(rng() % 9) - 4));
  return im;
}

RenderLayers full_layers(int w, int h) {
  RenderLayers l;
  l.color = random_image(w, h, 3, 1);
  l.variance = random_image(w, h, 3, 2);
  for (float& v : l.variance.data()) v = std::abs(v);
  l.albedo = random_image(w, h, 3, 3);
  l.normal = random_image(w, h, 3, 4);
  l.depth = random_image(w, h, 1, 5);
  l.metadata = {{"seed", "42"}, {"spp", "256"}, {"scene", "scenes/default.json"}, {"renderer", "pbls 0.1.0"}};
  return l;
}

void check_equal(const Image& a, const Image& b) {
  REQUIRE(a.width() == b.width());
  REQUIRE(a.height() == b.height());
  REQUIRE(a.channels() == b.channels());
  CHECK(a.data() == b.data());
}

}  // namespace

TEST_CASE("EXR round trip keeps every layer bit-exact, the metadata, NaN and Inf") {
  SUBCASE("all layers and metadata") {
    test::TempDir dir("exr-roundtrip");
    const RenderLayers l = full_layers(37, 23);
    const std::string path = dir.file("frame.exr");
    write_exr(path, l);
    const RenderLayers r = read_layers(path);
    check_equal(r.color, l.color);
    check_equal(r.variance, l.variance);
    check_equal(r.albedo, l.albedo);
    check_equal(r.normal, l.normal);
    check_equal(r.depth, l.depth);
    CHECK(r.metadata == l.metadata);

    // The file itself: float channels under the documented names (image.h),
    // the metadata as string attributes, so other tools can read them.
    auto in = OIIO::ImageInput::open(path);
    REQUIRE(in);
    const OIIO::ImageSpec& spec = in->spec();
    CHECK(spec.format == OIIO::TypeDesc::FLOAT);
    std::vector<std::string> names = spec.channelnames;
    std::sort(names.begin(), names.end());
    const std::vector<std::string> expected = {"B",          "G",          "R",         "albedo.B", "albedo.G",
                                               "albedo.R",   "depth.Z",    "normal.X",  "normal.Y", "normal.Z",
                                               "variance.B", "variance.G", "variance.R"};
    CHECK(names == expected);
    CHECK(spec.get_string_attribute("pbls:spp") == "256");
    CHECK(spec.get_string_attribute("pbls:scene") == "scenes/default.json");
  }
  SUBCASE("colour only: optional layers stay empty, NaN and Inf survive") {
    test::TempDir dir("exr-colour");
    RenderLayers l;
    l.color = random_image(8, 5, 3, 7);
    l.color.pixel(1, 1)[0] = std::numeric_limits<float>::quiet_NaN();
    l.color.pixel(2, 1)[2] = std::numeric_limits<float>::infinity();
    write_exr(dir.file("c.exr"), l);
    const RenderLayers r = read_layers(dir.file("c.exr"));
    CHECK(r.variance.empty());
    CHECK(r.albedo.empty());
    CHECK(r.normal.empty());
    CHECK(r.depth.empty());
    CHECK(r.metadata.empty());
    CHECK(std::isnan(r.color.pixel(1, 1)[0]));
    CHECK(r.color.pixel(2, 1)[2] == std::numeric_limits<float>::infinity());
    CHECK(r.color.pixel(3, 3)[1] == l.color.pixel(3, 3)[1]);
  }
}

TEST_CASE("bad layers and unreadable files are errors naming the path") {
  SUBCASE("write_exr: layers of the wrong shape") {
    test::TempDir dir("exr-bad");
    RenderLayers l = full_layers(6, 4);
    l.albedo = Image(5, 4, 3);
    try {
      write_exr(dir.file("bad.exr"), l);
      FAIL("no error");
    } catch (const Error& e) {
      const std::string m = e.what();
      CHECK(m.find("bad.exr") != std::string::npos);
      CHECK(m.find("albedo") != std::string::npos);
    }
    RenderLayers empty;
    CHECK_THROWS_AS(write_exr(dir.file("empty.exr"), empty), Error);
    CHECK(dir.entries().empty());
  }
  SUBCASE("read_layers: missing file, incomplete layer") {
    test::TempDir dir("read-errors");
    try {
      read_layers(dir.file("missing.exr"));
      FAIL("no error");
    } catch (const Error& e) {
      CHECK(std::string(e.what()).find("missing.exr") != std::string::npos);
    }
    // An EXR with a variance layer missing its blue channel.
    const int w = 2, h = 2;
    std::vector<float> px(size_t(w * h * 5), 0.5f);
    auto out = OIIO::ImageOutput::create(dir.file("partial.exr"));
    OIIO::ImageSpec spec(w, h, 5, OIIO::TypeDesc::FLOAT);
    spec.channelnames = {"R", "G", "B", "variance.R", "variance.G"};
    REQUIRE(out->open(dir.file("partial.exr"), spec));
    REQUIRE(out->write_image(OIIO::TypeDesc::FLOAT, px.data()));
    REQUIRE(out->close());
    try {
      read_layers(dir.file("partial.exr"));
      FAIL("no error");
    } catch (const Error& e) {
      const std::string m = e.what();
      CHECK(m.find("partial.exr") != std::string::npos);
      CHECK(m.find("variance") != std::string::npos);
    }
  }
}

TEST_CASE("read_layers reads foreign RGBA EXR, HDR and PNG files") {
  test::TempDir dir("foreign");
  const int w = 4, h = 3;
  // RGBA half EXR, as another renderer or compositor writes it.
  {
    std::vector<float> px(size_t(w * h * 4));
    for (size_t i = 0; i < px.size(); ++i) px[i] = 0.25f * float(i % 7);
    auto out = OIIO::ImageOutput::create(dir.file("rgba.exr"));
    REQUIRE(out);
    OIIO::ImageSpec spec(w, h, 4, OIIO::TypeDesc::HALF);
    REQUIRE(out->open(dir.file("rgba.exr"), spec));
    REQUIRE(out->write_image(OIIO::TypeDesc::FLOAT, px.data()));
    REQUIRE(out->close());
    const RenderLayers r = read_layers(dir.file("rgba.exr"));
    REQUIRE(r.color.channels() == 3);
    REQUIRE(r.color.width() == w);
    for (int p = 0; p < w * h; ++p)
      for (int c = 0; c < 3; ++c) CHECK(r.color.data()[size_t(3 * p + c)] == px[size_t(4 * p + c)]);
    CHECK(r.variance.empty());
  }
  // Radiance HDR: linear, RGBE (8-bit mantissa, so about 1% precision).
  {
    std::vector<float> px(size_t(w * h * 3), 0.0f);
    for (size_t i = 0; i < px.size(); ++i) px[i] = 0.1f + 3.0f * float(i) / float(px.size());
    auto out = OIIO::ImageOutput::create(dir.file("a.hdr"));
    REQUIRE(out);
    OIIO::ImageSpec spec(w, h, 3, OIIO::TypeDesc::FLOAT);
    REQUIRE(out->open(dir.file("a.hdr"), spec));
    REQUIRE(out->write_image(OIIO::TypeDesc::FLOAT, px.data()));
    REQUIRE(out->close());
    const RenderLayers r = read_layers(dir.file("a.hdr"));
    REQUIRE(r.color.data().size() == px.size());
    for (size_t i = 0; i < px.size(); ++i) CHECK(r.color.data()[i] == doctest::Approx(px[i]).epsilon(0.01));
  }
  // 8-bit sRGB PNG: decoded to linear with the sRGB EOTF (118 -> 0.1812).
  {
    std::vector<unsigned char> px(size_t(w * h * 3), 118);
    px[0] = 0;
    px[1] = 255;
    auto out = OIIO::ImageOutput::create(dir.file("a.png"));
    REQUIRE(out);
    OIIO::ImageSpec spec(w, h, 3, OIIO::TypeDesc::UINT8);
    REQUIRE(out->open(dir.file("a.png"), spec));
    REQUIRE(out->write_image(OIIO::TypeDesc::UINT8, px.data()));
    REQUIRE(out->close());
    const RenderLayers r = read_layers(dir.file("a.png"));
    CHECK(r.color.data()[0] == 0.0f);
    CHECK(r.color.data()[1] == doctest::Approx(1.0f).epsilon(1e-6));
    CHECK(r.color.data()[2] == doctest::Approx(0.18116).epsilon(1e-4));
  }
}
