/// @file plot.h
/// @brief Small PNG plots for the benchmarks' figures (docs/chapter7.md):
/// line and scatter plots with axes, ticks, labels and a legend, and 2D
/// fields on scattered points (scalars as coloured dots, vectors as arrows).
///
/// Drawn with OpenImageIO's ImageBufAlgo (render_line, render_box,
/// render_text) and written as 8-bit sRGB PNG through write_png_8bit, so a
/// file appears whole or not at all. Text needs the DejaVu Sans font
/// (Debian's fonts-dejavu-core, in .ci/quickstart's PACKAGES); without it
/// the plot is drawn without text and the write functions return false.
/// Colours are display values in [0, 1] (no colour management: these are
/// diagrams, not renders).
#pragma once

#include <array>
#include <limits>
#include <string>
#include <vector>

namespace pbls::render {

using Rgb = std::array<float, 3>;

struct PlotSeries {
  std::vector<double> x, y;
  Rgb color{0.f, 0.f, 0.f};
  enum class Style { Line, Points } style = Style::Line;
  std::string label;  ///< legend entry; empty: not in the legend
};

/// A series from its data, colour, style and legend label.
PlotSeries plot_series(std::vector<double> x, std::vector<double> y, Rgb color,
                       PlotSeries::Style style = PlotSeries::Style::Line, std::string label = {});

struct PlotAxes {
  std::string title, x_label, y_label;
  int width = 800, height = 500;  ///< pixels, >= 200 x 150
  /// Axis ranges; NaN takes the range from the data (with 4% padding).
  double x_min = std::numeric_limits<double>::quiet_NaN(), x_max = std::numeric_limits<double>::quiet_NaN();
  double y_min = std::numeric_limits<double>::quiet_NaN(), y_max = std::numeric_limits<double>::quiet_NaN();
  bool log_y = false;  ///< logarithmic y axis (y values must be > 0)
};

/// The data-to-pixel map of a plot, as the write functions use it (pixel
/// (0, 0) is the top-left corner; y grows downwards).
struct PlotFrame {
  int left = 0, right = 0, top = 0, bottom = 0;  ///< the plot area in pixels
  double x_min = 0, x_max = 1, y_min = 0, y_max = 1;
  bool log_y = false;
  std::array<double, 2> to_pixel(double x, double y) const;
};

/// The frame write_plot_png uses for these axes and series (ranges resolved
/// from the data where NaN). Throws pbls::Error for bad input, as below.
PlotFrame plot_frame(const PlotAxes& axes, const std::vector<PlotSeries>& series);

/// Writes a line/scatter plot. Throws pbls::Error (naming the series and
/// the point index) for mismatched x/y sizes, non-finite values, y <= 0 on
/// a log axis, an empty range, no series, or a bad size; nothing is written
/// then. Returns whether the text (title, labels, ticks, legend) was drawn.
bool write_plot_png(const std::string& path, const PlotAxes& axes, const std::vector<PlotSeries>& series);

/// Colour of a value t in [0, 1] (clamped) on a perceptually ordered map
/// from dark blue through green to yellow (viridis' five anchor colours,
/// linearly interpolated).
Rgb colormap(double t);

/// Scattered 2D points drawn as dots of `dot` pixels, coloured by `value`
/// over [value_min, value_max] (NaN: the data's range), with a colour bar.
/// The frame's ranges come from `axes` or the points. Throws pbls::Error
/// naming the point for non-finite input or mismatched sizes.
bool write_scalar_field_png(const std::string& path, const PlotAxes& axes,
                            const std::vector<std::array<double, 2>>& points, const std::vector<double>& value,
                            int dot = 3, double value_min = std::numeric_limits<double>::quiet_NaN(),
                            double value_max = std::numeric_limits<double>::quiet_NaN());

/// Vectors at 2D points drawn as arrows, the longest `max_arrow` pixels
/// long, coloured by magnitude; the caption line gives the largest
/// magnitude (above the frame, right). Throws as write_scalar_field_png.
bool write_vector_field_png(const std::string& path, const PlotAxes& axes,
                            const std::vector<std::array<double, 2>>& points,
                            const std::vector<std::array<double, 2>>& vectors, int max_arrow = 20);

}  // namespace pbls::render
