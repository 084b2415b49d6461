// PNG plots (render/imaging/plot.h): data land where the frame maps them,
// in their colour; text is drawn when the Debian font is present; bad data
// is refused with the series and point named and no file written.
#include "render/imaging/plot.h"

#include "pbls/base/error.h"
#include "test_skip.h"

#include <OpenImageIO/imageio.h>
#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <vector>

using namespace pbls;
using namespace pbls::render;

namespace {

struct Png {
  int w = 0, h = 0;
  std::vector<unsigned char> px;
  std::array<int, 3> at(double x, double y) const {
    const int i = int(std::lround(x)), j = int(std::lround(y));
    const size_t o = (size_t(j) * size_t(w) + size_t(i)) * 3;
    return {px[o], px[o + 1], px[o + 2]};
  }
};

Png read_png(const std::string& path) {
  auto in = OIIO::ImageInput::open(path);
  REQUIRE(in);
  Png p;
  p.w = in->spec().width;
  p.h = in->spec().height;
  REQUIRE(in->spec().nchannels == 3);
  p.px.resize(size_t(p.w) * size_t(p.h) * 3);
  REQUIRE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, p.px.data()));
  return p;
}

std::string tmp(const char* name) {
  const auto d = std::filesystem::temp_directory_path() / "pbls_test_plot";
  std::filesystem::create_directories(d);
  return (d / name).string();
}

bool close_to(const std::array<int, 3>& a, const Rgb& c);

// Some pixel of the 3 x 3 block around (x, y) has colour c (line pixels are
// rounded to the nearest integer position).
bool near_color(const Png& p, double x, double y, const Rgb& c) {
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx)
      if (close_to(p.at(x + dx, y + dy), c)) return true;
  return false;
}

bool close_to(const std::array<int, 3>& a, const Rgb& c) {
  for (int k = 0; k < 3; ++k)
    if (std::abs(a[k] - int(std::lround(255 * c[k]))) > 1) return false;  // 8-bit rounding
  return true;
}

}  // namespace

TEST_CASE("plot: a line and a point series land at their mapped pixels in their colours") {
  const PlotSeries line = plot_series({0.0, 1.0, 2.0}, {0.0, 1.0, 2.0}, {1.f, 0.f, 0.f}, PlotSeries::Style::Line, "y = x");
  const PlotSeries pts = plot_series({0.5, 1.5}, {1.8, 0.2}, {0.f, 0.f, 1.f}, PlotSeries::Style::Points, "points");
  PlotAxes a;
  a.title = "test plot";
  a.x_label = "x axis";
  a.y_label = "y axis";
  const std::string path = tmp("line.png");
  const bool text = write_plot_png(path, a, {line, pts});
  const PlotFrame f = plot_frame(a, {line, pts});
  const Png png = read_png(path);
  CHECK(png.w == a.width);
  CHECK(png.h == a.height);
  // A point along the line (within a pixel: lines are drawn between
  // rounded pixel positions) and each marker's centre.
  const auto mid = f.to_pixel(1.25, 1.25);
  CHECK(near_color(png, mid[0], mid[1], line.color));
  const auto p0 = f.to_pixel(0.5, 1.8), p1 = f.to_pixel(1.5, 0.2);
  CHECK(close_to(png.at(p0[0], p0[1]), pts.color));
  CHECK(close_to(png.at(p1[0], p1[1]), pts.color));
  // Away from data, grid and text: background white.
  const auto empty = f.to_pixel(1.9, 0.35);
  CHECK(close_to(png.at(empty[0], empty[1]), {1.f, 1.f, 1.f}));
  // The map itself: y up (row 0 at the top), range corners on the frame.
  const auto lo = f.to_pixel(f.x_min, f.y_min), hi = f.to_pixel(f.x_max, f.y_max);
  CHECK(lo[0] == doctest::Approx(f.left));
  CHECK(lo[1] == doctest::Approx(f.bottom));
  CHECK(hi[0] == doctest::Approx(f.right));
  CHECK(hi[1] == doctest::Approx(f.top));
  CHECK(f.top < f.bottom);
  // The data range padded by 4% on each side.
  CHECK(f.x_min == doctest::Approx(-0.08));
  CHECK(f.x_max == doctest::Approx(2.08));
  if (!text) PBLS_SKIP_TEST("the DejaVu Sans font is not installed (fonts-dejavu-core): no text drawn");
  // Text was drawn: the title's row holds dark pixels above the frame.
  int dark = 0;
  for (int y = 0; y < f.top; ++y)
    for (int x = 0; x < png.w; ++x) dark += png.at(x, y)[0] < 128;
  CHECK(dark > 10);
}

TEST_CASE("plot: log axis, scalar and vector fields map values to colours") {
  PlotAxes a;
  a.log_y = true;
  const PlotSeries s = plot_series({1, 2, 3}, {1e-3, 1e-1, 1e1}, {0.f, 0.5f, 0.f}, PlotSeries::Style::Points);
  const PlotFrame f = plot_frame(a, {s});
  // Equal ratios are equal pixel steps on a log axis.
  CHECK(f.to_pixel(1, 1e-3)[1] - f.to_pixel(2, 1e-1)[1] == doctest::Approx(f.to_pixel(2, 1e-1)[1] - f.to_pixel(3, 1e1)[1]));
  const std::string sp = tmp("scalar.png");
  std::vector<std::array<double, 2>> pts{{0, 0}, {1, 0}, {0, 1}, {1, 1}};
  write_scalar_field_png(sp, a, pts, {0.0, 1.0, 0.25, 0.5}, 5);
  const Png png = read_png(sp);
  PlotAxes b = a;
  b.log_y = false;
  // The same frame as the field's: ranges from the points, room for the colour bar.
  CHECK(close_to(png.at(81, 0), {1.f, 1.f, 1.f}));
  CHECK(colormap(0.0)[0] == doctest::Approx(0.267f));
  CHECK(colormap(1.0)[1] == doctest::Approx(0.906f));
  CHECK(colormap(2.0) == colormap(1.0));
  const std::string vp = tmp("vector.png");
  CHECK_NOTHROW(write_vector_field_png(vp, b, pts, {{1, 0}, {0, 1}, {0, 0}, {-1, -1}}));
  CHECK(std::filesystem::exists(vp));
}

TEST_CASE("plot: bad data is refused with the series and point named, nothing written") {
  const std::string path = tmp("bad.png");
  std::filesystem::remove(path);
  PlotAxes a;
  PlotSeries s = plot_series({0, 1, 2, 3}, {0, 1, std::numeric_limits<double>::quiet_NaN(), 3}, {}, PlotSeries::Style::Line, "err");
  CHECK_THROWS_WITH_AS(write_plot_png(path, a, {s}), "plot: series 0 (err) y at point 2 is not finite", Error);
  s.y = {0, 1};
  CHECK_THROWS_WITH_AS(write_plot_png(path, a, {s}), doctest::Contains("4 x values and 2 y values"), Error);
  s.y = {1, 0, 1, 1};
  a.log_y = true;
  CHECK_THROWS_WITH_AS(write_plot_png(path, a, {s}), doctest::Contains("y at point 1 is not positive on a log axis"),
                       Error);
  a.log_y = false;
  CHECK_THROWS_WITH_AS(write_plot_png(path, a, {}), "plot: no series", Error);
  a.width = 10;
  CHECK_THROWS_WITH_AS(write_plot_png(path, a, {s}), doctest::Contains("image size"), Error);
  a.width = 800;
  CHECK_THROWS_WITH_AS(write_scalar_field_png(path, a, {{0, 0}, {1, 1}}, {0.0, std::nan("")}),
                       "plot: value at point 1 is not finite", Error);
  CHECK_THROWS_WITH_AS(write_vector_field_png(path, a, {{0, 0}, {1, 1}}, {{0, 0}}),
                       doctest::Contains("vectors has 1 entries for 2 points"), Error);
  CHECK(!std::filesystem::exists(path));
}
