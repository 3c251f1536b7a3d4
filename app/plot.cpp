#include "app/plot.hpp"

#include <algorithm>
#include <cairo.h>
#include <cmath>

#include "app/canvas.hpp"
#include "app/plot_axes.hpp"
#include "core/error.hpp"

namespace liftopt::app {
namespace {

/// The Pareto plot's panels: smaller type than the pictures' axes, so a matrix of them fits.
AxesStyle panel_style() {
  AxesStyle s;
  s.background = 0.97, s.grid = 0.85, s.frame = 0.2;
  s.tick_font = 10, s.tick_gap_below = 4, s.tick_gap_left = 4;
  s.label_font = 12, s.xlabel_below = 20, s.ylabel_left = 48, s.ylabel_align = 1;
  return s;
}

AxisRange range_of(const ScatterData& d, std::size_t k) {
  double lo = INFINITY, hi = -INFINITY;
  for (const auto& p : d.points)
    if (std::isfinite(p[k])) lo = std::min(lo, p[k]), hi = std::max(hi, p[k]);
  if (!std::isfinite(lo)) return {0, 1};
  return padded_range(lo, hi);
}

/// One panel: objective kx against ky in the box (x0, y0, w, h).
void panel(cairo_t* cr, const ScatterData& d, std::size_t kx, std::size_t ky, double x0, double y0, double w, double h) {
  const AxisRange rx = range_of(d, kx), ry = range_of(d, ky);
  const Axes ax{x0, y0, w, h, rx.lo, rx.hi, ry.lo, ry.hi, false, false, panel_style()};
  ax.draw(cr, d.axis_labels[kx], d.axis_labels[ky]);
  // Dominated designs grey, the front red and joined in the order of the x objective (2D) .
  for (int pass = 0; pass < 2; ++pass)
    for (std::size_t i = 0; i < d.points.size(); ++i) {
      const auto& p = d.points[i];
      if (!std::isfinite(p[kx]) || !std::isfinite(p[ky]) || d.on_front[i] != (pass == 1)) continue;
      if (pass == 0) cairo_set_source_rgba(cr, 0.45, 0.45, 0.5, 0.7);
      else cairo_set_source_rgb(cr, 0.85, 0.1, 0.1);
      cairo_arc(cr, ax.X(p[kx]), ax.Y(p[ky]), pass == 1 ? 4.5 : 3, 0, 2 * M_PI);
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
    panel(cr, d, 0, 1, 90, 50, W - 130, H - 120);
    return;
  }
  // Lower triangle of the pairwise matrix: row i (y objective i), column j (x objective j), j < i.
  const double left = 90, top = 50, gap = 60;
  const double cell_w = (W - left - 30 - gap * (k - 2)) / (k - 1), cell_h = (H - top - 70 - gap * (k - 2)) / (k - 1);
  for (std::size_t i = 1; i < k; ++i)
    for (std::size_t j = 0; j < i; ++j)
      panel(cr, d, j, i, left + j * (cell_w + gap), top + (i - 1) * (cell_h + gap), cell_w, cell_h);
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
