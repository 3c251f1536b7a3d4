#include "app/plot_axes.hpp"

#include <algorithm>
#include <cairo.h>
#include <cmath>

#include "core/text.hpp"

namespace liftopt::app {

std::vector<double> nice_ticks(double lo, double hi) {
  const double span = hi - lo;
  if (!(span > 0) || !std::isfinite(span)) return {lo};
  const double raw = span / 4, mag = std::pow(10, std::floor(std::log10(raw)));
  const double step = raw / mag < 1.5 ? mag : raw / mag < 3.5 ? 2 * mag : raw / mag < 7.5 ? 5 * mag : 10 * mag;
  std::vector<double> t;
  for (double v = std::ceil(lo / step) * step; v <= hi + 1e-9 * span; v += step) t.push_back(std::abs(v) < 1e-12 * step ? 0 : v);
  return t;
}

std::vector<double> decade_ticks(double lo_exp, double hi_exp) {
  std::vector<double> t;
  if (!std::isfinite(lo_exp) || !std::isfinite(hi_exp)) return t;
  for (double e = std::ceil(lo_exp - 1e-9); e <= hi_exp + 1e-9; e += hi_exp - lo_exp > 8 ? 2 : 1) t.push_back(e);
  return t;
}

std::string tick_text(double v) { return core::format_general(v, 3); }

std::string decade_text(double exponent) {
  const int e = static_cast<int>(std::lround(exponent));
  if (e >= 0 && e <= 3) return std::to_string(static_cast<int>(std::lround(std::pow(10.0, e))));
  if (e < 0 && e >= -3) return "0." + std::string(static_cast<std::size_t>(-e - 1), '0') + "1";
  return "1e" + std::to_string(e);
}

double nice_ceil(double v) {
  if (!(v > 0) || !std::isfinite(v)) return 1;
  const double mag = std::pow(10, std::floor(std::log10(v)));
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0})
    if (v <= m * mag * (1 + 1e-12)) return m * mag;
  return 10 * mag;
}

AxisRange padded_range(double lo, double hi) {
  if (hi - lo < 1e-12 * std::max(1.0, std::abs(hi))) lo -= 0.5 * std::max(std::abs(lo), 1e-9), hi += 0.5 * std::max(std::abs(hi), 1e-9);
  const double pad = 0.06 * (hi - lo);
  return {lo - pad, hi + pad};
}

double Axes::X(double v) const { return x0 + ((xlog ? std::log10(v) : v) - xlo) / (xhi - xlo) * w; }
double Axes::Y(double v) const { return y0 + h - ((ylog ? std::log10(v) : v) - ylo) / (yhi - ylo) * h; }
std::vector<double> Axes::x_ticks() const { return xlog ? decade_ticks(xlo, xhi) : nice_ticks(xlo, xhi); }
std::vector<double> Axes::y_ticks() const { return ylog ? decade_ticks(ylo, yhi) : nice_ticks(ylo, yhi); }

void Axes::draw(cairo_t* cr, const std::string& xlabel, const std::string& ylabel, bool xtick_labels) const {
  const AxesStyle& s = style;
  // tick positions in the range's own coordinates (exponents on a log axis)
  const auto px = [&](double t) { return x0 + (t - xlo) / (xhi - xlo) * w; };
  const auto py = [&](double t) { return y0 + h - (t - ylo) / (yhi - ylo) * h; };
  const auto xlabel_of = [&](double t) { return xlog ? decade_text(t) : tick_text(t); };
  const auto ylabel_of = [&](double t) { return ylog ? decade_text(t) : tick_text(t); };
  const std::vector<double> xt = x_ticks(), yt = y_ticks();
  cairo_set_source_rgb(cr, s.background, s.background, s.background);
  cairo_rectangle(cr, x0, y0, w, h);
  cairo_fill(cr);
  cairo_set_line_width(cr, 1);
  cairo_set_source_rgb(cr, s.grid, s.grid, s.grid);
  for (double t : xt) cairo_move_to(cr, px(t), y0), cairo_line_to(cr, px(t), y0 + h);
  for (double t : yt) cairo_move_to(cr, x0, py(t)), cairo_line_to(cr, x0 + w, py(t));
  cairo_stroke(cr);
  cairo_set_source_rgb(cr, s.frame, s.frame, s.frame);
  cairo_rectangle(cr, x0, y0, w, h);
  cairo_stroke(cr);
  if (xtick_labels)
    for (double t : xt) draw_text(cr, px(t), y0 + h + s.tick_gap_below, xlabel_of(t), s.tick_font, 0.5, 0);
  for (double t : yt) draw_text(cr, x0 - s.tick_gap_left, py(t), ylabel_of(t), s.tick_font, 1, 0.5);
  if (!xlabel.empty()) draw_text(cr, x0 + w / 2, y0 + h + s.xlabel_below, xlabel, s.label_font, 0.5, 0);
  if (!ylabel.empty()) draw_text(cr, x0 - s.ylabel_left, y0 + h / 2, ylabel, s.label_font, 0.5, s.ylabel_align, true);
}

void Axes::clip(cairo_t* cr) const {
  cairo_rectangle(cr, x0, y0, w, h);
  cairo_clip(cr);
}

}  // namespace liftopt::app
