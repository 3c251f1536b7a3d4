#include "app/plot.hpp"

#include <algorithm>
#include <cairo.h>
#include <cmath>

#include "app/canvas.hpp"
#include "core/error.hpp"

namespace liftopt::app {
namespace {

struct Range {
  double lo, hi;
};

Range range_of(const ScatterData& d, std::size_t k) {
  double lo = INFINITY, hi = -INFINITY;
  for (const auto& p : d.points)
    if (std::isfinite(p[k])) lo = std::min(lo, p[k]), hi = std::max(hi, p[k]);
  if (!std::isfinite(lo)) return {0, 1};
  if (hi - lo < 1e-12 * std::max(1.0, std::abs(hi))) lo -= 0.5 * std::max(std::abs(lo), 1e-9), hi += 0.5 * std::max(std::abs(hi), 1e-9);
  const double pad = 0.06 * (hi - lo);
  return {lo - pad, hi + pad};
}

/// One panel: objective kx against ky in the box (x0, y0, w, h).
void panel(cairo_t* cr, const ScatterData& d, std::size_t kx, std::size_t ky, double x0, double y0, double w, double h,
           bool labels) {
  const Range rx = range_of(d, kx), ry = range_of(d, ky);
  auto X = [&](double v) { return x0 + (v - rx.lo) / (rx.hi - rx.lo) * w; };
  auto Y = [&](double v) { return y0 + h - (v - ry.lo) / (ry.hi - ry.lo) * h; };
  cairo_set_source_rgb(cr, 0.97, 0.97, 0.97);
  cairo_rectangle(cr, x0, y0, w, h);
  cairo_fill(cr);
  cairo_set_line_width(cr, 1);
  cairo_set_source_rgb(cr, 0.85, 0.85, 0.85);
  for (double t : nice_ticks(rx.lo, rx.hi)) cairo_move_to(cr, X(t), y0), cairo_line_to(cr, X(t), y0 + h);
  for (double t : nice_ticks(ry.lo, ry.hi)) cairo_move_to(cr, x0, Y(t)), cairo_line_to(cr, x0 + w, Y(t));
  cairo_stroke(cr);
  cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
  cairo_rectangle(cr, x0, y0, w, h);
  cairo_stroke(cr);
  for (double t : nice_ticks(rx.lo, rx.hi)) draw_text(cr, X(t), y0 + h + 4, tick_text(t), 10, 0.5, 0);
  for (double t : nice_ticks(ry.lo, ry.hi)) draw_text(cr, x0 - 4, Y(t), tick_text(t), 10, 1, 0.5);
  if (labels) {
    draw_text(cr, x0 + w / 2, y0 + h + 20, d.axis_labels[kx], 12, 0.5, 0);
    draw_text(cr, x0 - 48, y0 + h / 2, d.axis_labels[ky], 12, 0.5, 1, true);
  }
  // Dominated designs grey, the front red and joined in the order of the x objective (2D) .
  for (int pass = 0; pass < 2; ++pass)
    for (std::size_t i = 0; i < d.points.size(); ++i) {
      const auto& p = d.points[i];
      if (!std::isfinite(p[kx]) || !std::isfinite(p[ky]) || d.on_front[i] != (pass == 1)) continue;
      if (pass == 0) cairo_set_source_rgba(cr, 0.45, 0.45, 0.5, 0.7);
      else cairo_set_source_rgb(cr, 0.85, 0.1, 0.1);
      cairo_arc(cr, X(p[kx]), Y(p[ky]), pass == 1 ? 4.5 : 3, 0, 2 * M_PI);
      cairo_fill(cr);
    }
}

void draw(cairo_t* cr, const ScatterData& d, double W, double H) {
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_source_rgb(cr, 0, 0, 0);
  draw_text(cr, W / 2, 14, d.title, 14, 0.5, 0);
  cairo_set_source_rgb(cr, 0.85, 0.1, 0.1);
  draw_text(cr, W - 12, 16, "red: Pareto front   grey: dominated", 11, 1, 0);
  const std::size_t k = d.axis_labels.size();
  if (k == 2) {
    panel(cr, d, 0, 1, 90, 50, W - 130, H - 120, true);
    return;
  }
  // Lower triangle of the pairwise matrix: row i (y objective i), column j (x objective j), j < i.
  const double left = 90, top = 50, gap = 60;
  const double cell_w = (W - left - 30 - gap * (k - 2)) / (k - 1), cell_h = (H - top - 70 - gap * (k - 2)) / (k - 1);
  for (std::size_t i = 1; i < k; ++i)
    for (std::size_t j = 0; j < i; ++j)
      panel(cr, d, j, i, left + j * (cell_w + gap), top + (i - 1) * (cell_h + gap), cell_w, cell_h, true);
}

}  // namespace

void write_scatter_plot(const std::string& path, const ScatterData& data) {
  check_picture_path(path);
  if (data.axis_labels.size() < 2) throw core::InputError(path + ": a Pareto plot needs at least two objectives");
  const std::size_t k = data.axis_labels.size();
  const int W = k == 2 ? 800 : static_cast<int>(380 * (k - 1) + 60);
  const int H = k == 2 ? 600 : static_cast<int>(330 * (k - 1) + 40);
  write_picture(path, W, H, [&](cairo_t* cr) { draw(cr, data, W, H); });
}

}  // namespace liftopt::app
