// PNG plots through OpenImageIO's drawing routines (plot.h).
#include "render/imaging/plot.h"

#include "pbls/base/error.h"
#include "render/imaging/color.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdint>

namespace pbls::render {

namespace {

namespace IBA = OIIO::ImageBufAlgo;

constexpr const char* kFont = "DejaVuSans";
constexpr int kFontSize = 14;

// Distinct colours for data series are the caller's; these are the frame's.
constexpr Rgb kInk{0.f, 0.f, 0.f};
constexpr Rgb kGrid{0.88f, 0.88f, 0.88f};

std::string tick_text(double v) {
  char b[32];
  if (v != 0.0 && (std::abs(v) >= 1e5 || std::abs(v) < 1e-3))
    std::snprintf(b, sizeof b, "%.0e", v);
  else
    std::snprintf(b, sizeof b, "%g", v);
  return b;
}

// Tick positions at 1, 2 or 5 times a power of ten, about `want` of them.
std::vector<double> nice_ticks(double lo, double hi, int want) {
  const double raw = (hi - lo) / std::max(1, want);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * mag >= raw) {
      step = m * mag;
      break;
    }
  std::vector<double> t;
  for (double v = std::ceil(lo / step) * step; v <= hi + 1e-9 * step; v += step)
    t.push_back(std::abs(v) < 1e-12 * step ? 0.0 : v);
  return t;
}

class Canvas {
 public:
  Canvas(int w, int h) : buf_(OIIO::ImageSpec(w, h, 3, OIIO::TypeDesc::FLOAT)) {
    IBA::fill(buf_, {1.f, 1.f, 1.f});
  }
  void line(double x0, double y0, double x1, double y1, const Rgb& c, int width = 1) {
    // Thick lines as parallel 1-pixel lines offset across the direction.
    const bool steep = std::abs(y1 - y0) > std::abs(x1 - x0);
    for (int o = -(width - 1) / 2; o <= width / 2; ++o) {
      const double dx = steep ? o : 0.0, dy = steep ? 0.0 : o;
      IBA::render_line(buf_, int(std::lround(x0 + dx)), int(std::lround(y0 + dy)), int(std::lround(x1 + dx)),
                       int(std::lround(y1 + dy)), {c[0], c[1], c[2]}, true);
    }
  }
  void box(int x0, int y0, int x1, int y1, const Rgb& c, bool fill) {
    IBA::render_box(buf_, x0, y0, x1, y1, {c[0], c[1], c[2]}, fill);
  }
  // Text with its left edge at x (align 0), centred (1) or right edge (2);
  // y is the baseline. Returns false when the font is missing.
  bool text(int x, int y, const std::string& s, int align = 0, const Rgb& c = kInk, int size = kFontSize) {
    if (s.empty()) return true;
    const OIIO::ROI r = IBA::text_size(s, size, kFont);
    if (!r.defined()) {
      text_ok_ = false;
      return false;
    }
    const int w = r.width();
    const int x0 = align == 0 ? x : align == 1 ? x - w / 2 : x - w;
    const bool ok = IBA::render_text(buf_, x0, y, s, size, kFont, {c[0], c[1], c[2]});
    text_ok_ &= ok;
    return ok;
  }
  int text_width(const std::string& s) const {
    const OIIO::ROI r = IBA::text_size(s, kFontSize, kFont);
    return r.defined() ? r.width() : 0;
  }
  bool text_ok() const { return text_ok_; }
  void write(const std::string& path) {
    const OIIO::ImageSpec& s = buf_.spec();
    std::vector<float> px(size_t(s.width) * size_t(s.height) * 3);
    buf_.get_pixels(OIIO::ROI(0, s.width, 0, s.height, 0, 1, 0, 3), OIIO::TypeDesc::FLOAT, px.data());
    std::vector<std::uint8_t> bytes(px.size());
    for (size_t i = 0; i < px.size(); ++i)
      bytes[i] = std::uint8_t(std::lround(255.0f * std::clamp(px[i], 0.0f, 1.0f)));
    write_png_8bit(path, s.width, s.height, 3, bytes);
  }

 private:
  OIIO::ImageBuf buf_;
  bool text_ok_ = true;
};

void check_size(const PlotAxes& a) {
  if (a.width < 200 || a.height < 150 || a.width > 8000 || a.height > 8000)
    throw Error("plot: image size " + std::to_string(a.width) + " x " + std::to_string(a.height) +
                " is outside 200 x 150 .. 8000 x 8000");
}

void finite_or_throw(double v, const std::string& what) {
  if (!std::isfinite(v)) throw Error("plot: " + what + " is not finite");
}

// Resolves NaN range ends from [lo, hi] of the data, with 4% padding; a
// zero-width range is widened by 1 (or 10% of the value).
void resolve(double& mn, double& mx, double lo, double hi, bool log, const char* axis) {
  if (log) {
    lo = std::log10(lo);
    hi = std::log10(hi);
  }
  if (hi == lo) {
    const double d = lo == 0.0 ? 1.0 : 0.1 * std::abs(lo);
    lo -= d;
    hi += d;
  }
  const double pad = 0.04 * (hi - lo);
  if (std::isnan(mn)) mn = log ? std::pow(10.0, lo - pad) : lo - pad;
  if (std::isnan(mx)) mx = log ? std::pow(10.0, hi + pad) : hi + pad;
  if (!(mx > mn) || !std::isfinite(mn) || !std::isfinite(mx) || (log && !(mn > 0.0)))
    throw Error(std::string("plot: empty or invalid ") + axis + " range");
}

// The frame: room for the title above, tick labels and the x label below,
// tick labels and the y label to the left; `extra_right` for a colour bar.
PlotFrame make_frame(const PlotAxes& a, double x_lo, double x_hi, double y_lo, double y_hi, int extra_right) {
  PlotFrame f;
  f.left = 80;
  f.right = a.width - 20 - extra_right;
  f.top = a.title.empty() ? 15 : 35;
  f.bottom = a.height - (a.x_label.empty() ? 30 : 50);
  f.x_min = a.x_min;
  f.x_max = a.x_max;
  f.y_min = a.y_min;
  f.y_max = a.y_max;
  f.log_y = a.log_y;
  resolve(f.x_min, f.x_max, x_lo, x_hi, false, "x");
  resolve(f.y_min, f.y_max, y_lo, y_hi, a.log_y, "y");
  return f;
}

void draw_frame(Canvas& c, const PlotAxes& a, const PlotFrame& f) {
  // Grid and ticks.
  for (double t : nice_ticks(f.x_min, f.x_max, 6)) {
    const double px = f.to_pixel(t, f.log_y ? f.y_min : f.y_min)[0];
    c.line(px, f.top, px, f.bottom, kGrid);
    c.line(px, f.bottom, px, f.bottom + 5, kInk);
    c.text(int(px), f.bottom + 20, tick_text(t), 1);
  }
  std::vector<double> yt;
  if (f.log_y) {
    for (double e = std::ceil(std::log10(f.y_min)); e <= std::floor(std::log10(f.y_max)); e += 1.0)
      yt.push_back(std::pow(10.0, e));
    if (yt.size() > 10) {  // thin out decades
      std::vector<double> thin;
      for (size_t i = 0; i < yt.size(); i += (yt.size() + 7) / 8) thin.push_back(yt[i]);
      yt = thin;
    }
  } else {
    yt = nice_ticks(f.y_min, f.y_max, 5);
  }
  for (double t : yt) {
    const double py = f.to_pixel(f.x_min, t)[1];
    c.line(f.left, py, f.right, py, kGrid);
    c.line(f.left - 5, py, f.left, py, kInk);
    c.text(f.left - 8, int(py) + 5, tick_text(t), 2);
  }
  c.box(f.left, f.top, f.right, f.bottom, kInk, false);
  c.text((f.left + f.right) / 2, f.top - 12, a.title, 1);
  c.text((f.left + f.right) / 2, a.height - 10, a.x_label, 1);
  // The y label goes above the axis (OIIO draws horizontal text only).
  if (!a.y_label.empty()) c.text(8, f.top - 12 + (a.title.empty() ? 0 : 0), a.y_label, 0);
}

void check_points(const std::vector<std::array<double, 2>>& points, size_t n_values, const char* what) {
  if (points.empty()) throw Error("plot: no points");
  if (n_values != points.size())
    throw Error(std::string("plot: ") + what + " has " + std::to_string(n_values) + " entries for " +
                std::to_string(points.size()) + " points");
  for (size_t i = 0; i < points.size(); ++i)
    for (int k = 0; k < 2; ++k) finite_or_throw(points[i][k], "position of point " + std::to_string(i));
}

PlotFrame field_frame(const PlotAxes& a, const std::vector<std::array<double, 2>>& points, int extra_right) {
  double xl = points[0][0], xh = xl, yl = points[0][1], yh = yl;
  for (const auto& p : points) {
    xl = std::min(xl, p[0]);
    xh = std::max(xh, p[0]);
    yl = std::min(yl, p[1]);
    yh = std::max(yh, p[1]);
  }
  PlotAxes b = a;
  b.log_y = false;
  return make_frame(b, xl, xh, yl, yh, extra_right);
}

}  // namespace

PlotSeries plot_series(std::vector<double> x, std::vector<double> y, Rgb color, PlotSeries::Style style,
                       std::string label) {
  PlotSeries s;
  s.x = std::move(x);
  s.y = std::move(y);
  s.color = color;
  s.style = style;
  s.label = std::move(label);
  return s;
}

std::array<double, 2> PlotFrame::to_pixel(double x, double y) const {
  const double tx = (x - x_min) / (x_max - x_min);
  const double ty = log_y ? (std::log10(y) - std::log10(y_min)) / (std::log10(y_max) - std::log10(y_min))
                          : (y - y_min) / (y_max - y_min);
  return {left + tx * (right - left), bottom - ty * (bottom - top)};
}

PlotFrame plot_frame(const PlotAxes& a, const std::vector<PlotSeries>& series) {
  check_size(a);
  if (series.empty()) throw Error("plot: no series");
  double xl = INFINITY, xh = -INFINITY, yl = INFINITY, yh = -INFINITY;
  for (size_t s = 0; s < series.size(); ++s) {
    const PlotSeries& ps = series[s];
    const std::string name = "series " + std::to_string(s) + (ps.label.empty() ? "" : " (" + ps.label + ")");
    if (ps.x.size() != ps.y.size())
      throw Error("plot: " + name + " has " + std::to_string(ps.x.size()) + " x values and " +
                  std::to_string(ps.y.size()) + " y values");
    for (size_t i = 0; i < ps.x.size(); ++i) {
      finite_or_throw(ps.x[i], name + " x at point " + std::to_string(i));
      finite_or_throw(ps.y[i], name + " y at point " + std::to_string(i));
      if (a.log_y && !(ps.y[i] > 0.0))
        throw Error("plot: " + name + " y at point " + std::to_string(i) + " is not positive on a log axis");
      xl = std::min(xl, ps.x[i]);
      xh = std::max(xh, ps.x[i]);
      yl = std::min(yl, ps.y[i]);
      yh = std::max(yh, ps.y[i]);
    }
  }
  if (!(xh >= xl)) throw Error("plot: the series hold no points");
  return make_frame(a, xl, xh, yl, yh, 0);
}

bool write_plot_png(const std::string& path, const PlotAxes& a, const std::vector<PlotSeries>& series) {
  if (path.empty()) throw Error("plot: empty output path");
  const PlotFrame f = plot_frame(a, series);
  Canvas c(a.width, a.height);
  draw_frame(c, a, f);
  for (const PlotSeries& s : series) {
    for (size_t i = 0; i < s.x.size(); ++i) {
      const auto p = f.to_pixel(s.x[i], s.y[i]);
      if (s.style == PlotSeries::Style::Line) {
        if (i == 0) continue;
        const auto q = f.to_pixel(s.x[i - 1], s.y[i - 1]);
        c.line(q[0], q[1], p[0], p[1], s.color, 2);
      } else {
        const int x = int(std::lround(p[0])), y = int(std::lround(p[1]));
        c.box(x - 2, y - 2, x + 2, y + 2, s.color, true);
      }
    }
  }
  // Legend, top right inside the frame.
  int row = 0, widest = 0;
  for (const PlotSeries& s : series) widest = std::max(widest, c.text_width(s.label));
  for (const PlotSeries& s : series) {
    if (s.label.empty()) continue;
    const int y = f.top + 18 + 18 * row++;
    const int x = f.right - widest - 40;
    c.line(x, y - 5, x + 22, y - 5, s.color, 3);
    c.text(x + 28, y, s.label);
  }
  c.write(path);
  return c.text_ok();
}

Rgb colormap(double t) {
  // viridis at 0, 0.25, 0.5, 0.75, 1 (#440154 #3b528b #21918c #5ec962 #fde725)
  static constexpr float k[5][3] = {{0.267f, 0.005f, 0.329f},
                                    {0.231f, 0.322f, 0.545f},
                                    {0.129f, 0.569f, 0.549f},
                                    {0.369f, 0.788f, 0.384f},
                                    {0.992f, 0.906f, 0.145f}};
  t = std::isfinite(t) ? std::clamp(t, 0.0, 1.0) : 0.0;
  const double s = t * 4.0;
  const int i = std::min(3, int(s));
  const float u = float(s - i);
  return {k[i][0] + u * (k[i + 1][0] - k[i][0]), k[i][1] + u * (k[i + 1][1] - k[i][1]),
          k[i][2] + u * (k[i + 1][2] - k[i][2])};
}

bool write_scalar_field_png(const std::string& path, const PlotAxes& a,
                            const std::vector<std::array<double, 2>>& points, const std::vector<double>& value,
                            int dot, double vmin, double vmax) {
  if (path.empty()) throw Error("plot: empty output path");
  check_size(a);
  check_points(points, value.size(), "value");
  double lo = INFINITY, hi = -INFINITY;
  for (size_t i = 0; i < value.size(); ++i) {
    finite_or_throw(value[i], "value at point " + std::to_string(i));
    lo = std::min(lo, value[i]);
    hi = std::max(hi, value[i]);
  }
  if (std::isnan(vmin)) vmin = lo;
  if (std::isnan(vmax)) vmax = hi;
  if (!(vmax > vmin)) vmax = vmin + 1.0;
  const PlotFrame f = field_frame(a, points, 70);
  Canvas c(a.width, a.height);
  draw_frame(c, a, f);
  const int r = std::max(0, dot / 2);
  for (size_t i = 0; i < points.size(); ++i) {
    const auto p = f.to_pixel(points[i][0], points[i][1]);
    const int x = int(std::lround(p[0])), y = int(std::lround(p[1]));
    c.box(x - r, y - r, x + r, y + r, colormap((value[i] - vmin) / (vmax - vmin)), true);
  }
  // Colour bar right of the frame, value_max at the top.
  const int bx = f.right + 12, bw = 16;
  for (int y = f.top; y <= f.bottom; ++y)
    c.line(bx, y, bx + bw, y, colormap(double(f.bottom - y) / double(f.bottom - f.top)));
  c.box(bx, f.top, bx + bw, f.bottom, kInk, false);
  c.text(bx, f.top - 4, tick_text(vmax));
  c.text(bx, f.bottom + 16, tick_text(vmin));
  c.write(path);
  return c.text_ok();
}

bool write_vector_field_png(const std::string& path, const PlotAxes& a,
                            const std::vector<std::array<double, 2>>& points,
                            const std::vector<std::array<double, 2>>& vectors, int max_arrow) {
  if (path.empty()) throw Error("plot: empty output path");
  check_size(a);
  check_points(points, vectors.size(), "vectors");
  double vmax = 0.0;
  for (size_t i = 0; i < vectors.size(); ++i) {
    for (int k = 0; k < 2; ++k) finite_or_throw(vectors[i][k], "vector at point " + std::to_string(i));
    vmax = std::max(vmax, std::hypot(vectors[i][0], vectors[i][1]));
  }
  const PlotFrame f = field_frame(a, points, 0);
  Canvas c(a.width, a.height);
  draw_frame(c, a, f);
  const double scale = vmax > 0.0 ? max_arrow / vmax : 0.0;
  for (size_t i = 0; i < points.size(); ++i) {
    const auto p = f.to_pixel(points[i][0], points[i][1]);
    const double m = std::hypot(vectors[i][0], vectors[i][1]);
    const Rgb col = colormap(vmax > 0.0 ? 0.85 * m / vmax : 0.0);
    // Pixel y grows downwards.
    const double dx = vectors[i][0] * scale, dy = -vectors[i][1] * scale;
    const double qx = p[0] + dx, qy = p[1] + dy;
    c.line(p[0], p[1], qx, qy, col);
    const double len = std::hypot(dx, dy);
    if (len >= 4.0) {  // head: two strokes at +-30 degrees, 30% of the length
      const double ux = dx / len, uy = dy / len, hl = 0.3 * len, cs = 0.866, sn = 0.5;
      c.line(qx, qy, qx - hl * (cs * ux - sn * uy), qy - hl * (sn * ux + cs * uy), col);
      c.line(qx, qy, qx - hl * (cs * ux + sn * uy), qy - hl * (-sn * ux + cs * uy), col);
    } else {
      c.box(int(std::lround(p[0])), int(std::lround(p[1])), int(std::lround(p[0])), int(std::lround(p[1])), col,
            true);
    }
  }
  c.text(f.right, f.top - 12, "longest arrow |v| = " + tick_text(vmax), 2);
  c.write(path);
  return c.text_ok();
}

}  // namespace pbls::render
