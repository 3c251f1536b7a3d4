#pragma once
#include <string>
#include <vector>

#include "app/canvas.hpp"

/// The axes of every x-y plot liftopt draws (the Pareto plot, the time series, the collision spectrum): nice
/// tick values, the data-to-pixel mapping, linear or logarithmic, and the frame with its grid, ticks and labels.
/// cairo stays in plot_axes.cpp.
namespace liftopt::app {

/// "Nice" tick positions covering [lo, hi]: span / 4 rounded to 1, 2 or 5 x 10^k apart (two to seven ticks); a tick at zero is
/// exactly 0. A range that is empty or not a number gives {lo}.
std::vector<double> nice_ticks(double lo, double hi);

/// Ticks of a logarithmic axis over exponents [lo_exp, hi_exp] (log10 of the data): every whole decade, every
/// second one beyond 8 decades.
std::vector<double> decade_ticks(double lo_exp, double hi_exp);

/// A linear tick label with 3 significant digits ("0.3", "1.5e+03").
std::string tick_text(double v);

/// A logarithmic tick label for the decade 10^exponent: "0.01" to "1000" written out, "1e-4" and "1e4" beyond.
std::string decade_text(double exponent);

/// `v` rounded up to 1, 2, 2.5 or 5 x 10^k (the top of a colour bar); 1 for a value that is not > 0.
double nice_ceil(double v);

struct AxisRange {
  double lo, hi;
};

/// The axis range of data spanning [lo, hi]: 6 % of the span beyond each end, and a range of half the value's
/// size either side when the data hardly spans anything (a constant series), so the axis never collapses.
AxisRange padded_range(double lo, double hi);

/// How a frame looks: grey levels, font sizes (px) and the distances of the labels from the frame (px).
struct AxesStyle {
  double background = 0.98, grid = 0.86, frame = 0.15;  ///< grey levels; tick and axis labels take the frame's
  double tick_font = 11, tick_gap_below = 5, tick_gap_left = 6;
  double label_font = 13, xlabel_below = 24, ylabel_left = 62;
  double ylabel_align = 0;  ///< align_y of the rotated y label (draw_text): 0 reads away from the frame, 1 towards
};

/// An x-y plot frame: a box in device pixels and the data range it shows (exponents, log10 of the data, on a
/// logarithmic axis).
struct Axes {
  double x0, y0, w, h;        ///< device box (y down)
  double xlo, xhi, ylo, yhi;  ///< data range (log10 values when the axis is logarithmic)
  bool xlog = false, ylog = false;
  AxesStyle style{};

  /// Device x of a data value (a log axis takes the value itself, not its exponent).
  double X(double v) const;
  double Y(double v) const;
  /// The ticks of each axis, in the range's coordinates (exponents on a log axis).
  std::vector<double> x_ticks() const;
  std::vector<double> y_ticks() const;

  /// Background, grid at the ticks, frame, tick labels (x ones only with `xtick_labels`) and axis labels (an
  /// empty x label is left out).
  void draw(cairo_t* cr, const std::string& xlabel, const std::string& ylabel, bool xtick_labels = true) const;
  /// Clips drawing to the box (inside cairo_save / cairo_restore).
  void clip(cairo_t* cr) const;
};

}  // namespace liftopt::app
