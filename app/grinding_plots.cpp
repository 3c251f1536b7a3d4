#include "app/grinding_plots.hpp"

#include <algorithm>
#include <cairo.h>
#include <cmath>

#include "app/canvas.hpp"
#include "app/plot_axes.hpp"
#include "core/text.hpp"

namespace liftopt::app {
namespace {

constexpr int width_px = 760, height_px = 480;

}  // namespace

void write_grinding_passing_plot(const std::string& path, const objectives::grinding::GrindingFigures& g, const std::string& title) {
  const auto& w = g.window;
  write_picture(path, width_px, height_px, [&](cairo_t* cr) {
    const double W = width_px, H = height_px;
    cairo_set_source_rgb(cr, 0, 0, 0);
    draw_text(cr, W / 2, 12, title, 15, 0.5, 0);
    // sizes in um; the class bounds from the pan's upper bound to the top size
    const double xlo = std::floor(std::log10(w.classes.upper_m.back() * 1e6)), xhi = std::ceil(std::log10(w.classes.upper_m.front() * 1e6));
    const Axes ax{80, 44, W - 80 - 170, H - 44 - 62, xlo, xhi, 0, 100, true, false};
    ax.draw(cr, "size (um)", "cumulative passing (% of mass)");
    static constexpr double colours[6][3] = {{0.3, 0.3, 0.3}, {0.1, 0.3, 0.75}, {0.1, 0.6, 0.2}, {0.85, 0.5, 0.05}, {0.8, 0.1, 0.1}, {0.55, 0.2, 0.65}};
    double legend_y = ax.y0 + 10;
    for (std::size_t s = 0; s < w.states.size(); ++s) {
      const auto& c = colours[s % 6];
      cairo_save(cr);
      ax.clip(cr);
      cairo_set_source_rgb(cr, c[0], c[1], c[2]);
      cairo_set_line_width(cr, 2);
      // passing at each class bound, finest first: P(x_i) = sum of the classes from i down
      double acc = 0;
      std::vector<std::pair<double, double>> pts;
      for (int i = w.classes.size() - 1; i >= 0; --i) {
        acc += w.states[s].mass_fraction[static_cast<std::size_t>(i)];
        pts.emplace_back(w.classes.upper_m[static_cast<std::size_t>(i)] * 1e6, 100 * acc);
      }
      for (std::size_t k = 0; k < pts.size(); ++k)
        (k ? cairo_line_to : cairo_move_to)(cr, ax.X(pts[k].first), ax.Y(pts[k].second));
      cairo_stroke(cr);
      cairo_restore(cr);
      cairo_set_source_rgb(cr, c[0], c[1], c[2]);
      cairo_rectangle(cr, ax.x0 + ax.w + 14, legend_y, 18, 4);
      cairo_fill(cr);
      cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
      const double t = w.states[s].time_s;
      // a continuous mill's curves are its steady products at mean residence times tau
      draw_text(cr, ax.x0 + ax.w + 38, legend_y + 2,
                s == 0 ? "feed" : (g.window.continuous ? "tau " : "") + core::format_number(t / 60, 3) + " min", 12, 0, 0.5);
      draw_text(cr, ax.x0 + ax.w + 38, legend_y + 17, "P80 " + core::format_number(w.P80_m[s] * 1e6, 3) + " um", 11, 0, 0.5);
      legend_y += 40;
    }
    // the target
    cairo_set_source_rgb(cr, 0.4, 0.4, 0.4);
    const double dash = 4;
    cairo_set_dash(cr, &dash, 1, 0);
    cairo_move_to(cr, ax.X(g.ore.target_P80_m * 1e6), ax.y0);
    cairo_line_to(cr, ax.X(g.ore.target_P80_m * 1e6), ax.y0 + ax.h);
    cairo_move_to(cr, ax.x0, ax.Y(80));
    cairo_line_to(cr, ax.x0 + ax.w, ax.Y(80));
    cairo_stroke(cr);
  });
}

void write_breakage_rate_plot(const std::string& path, const objectives::grinding::GrindingFigures& g, const std::string& title) {
  const auto& w = g.window;
  write_picture(path, width_px, height_px, [&](cairo_t* cr) {
    const double W = width_px, H = height_px;
    cairo_set_source_rgb(cr, 0, 0, 0);
    draw_text(cr, W / 2, 12, title, 15, 0.5, 0);
    double smin = INFINITY, smax = 0;
    for (int i = 0; i + 1 < w.classes.size(); ++i) {
      const double s = w.kinetics.S_per_s[static_cast<std::size_t>(i)] * 60;
      if (s > 0) smin = std::min(smin, s), smax = std::max(smax, s);
    }
    const double xlo = std::floor(std::log10(w.classes.upper_m.back() * 1e6)), xhi = std::ceil(std::log10(w.classes.upper_m.front() * 1e6));
    if (!(smax > 0)) {
      const Axes ax{80, 44, W - 80 - 40, H - 44 - 62, xlo, xhi, -3, 0, true, true};
      ax.draw(cr, "particle size (um)", "specific breakage rate S (1/min)");
      draw_text(cr, ax.x0 + ax.w / 2, ax.y0 + ax.h / 2, "no breakage: no collision nipped ore", 13, 0.5, 0.5);
      return;
    }
    const Axes ax{80, 44, W - 80 - 40, H - 44 - 62, xlo, xhi, std::floor(std::log10(smin)), std::ceil(std::log10(smax)), true, true};
    ax.draw(cr, "particle size (um)", "specific breakage rate S (1/min)");
    cairo_save(cr);
    ax.clip(cr);
    // the batches, thin grey; the window, bold
    cairo_set_source_rgb(cr, 0.65, 0.65, 0.65);
    cairo_set_line_width(cr, 1);
    const auto line = [&](const std::vector<double>& S) {
      bool first = true;
      for (int i = 0; i + 1 < w.classes.size(); ++i) {
        const double s = S[static_cast<std::size_t>(i)] * 60;
        if (!(s > 0)) continue;
        (first ? cairo_move_to : cairo_line_to)(cr, ax.X(w.classes.representative_m(i) * 1e6), ax.Y(s));
        first = false;
      }
      cairo_stroke(cr);
    };
    for (const auto& S : g.S_per_s_by_batch) line(S);
    cairo_set_source_rgb(cr, 0.1, 0.3, 0.75);
    cairo_set_line_width(cr, 2.5);
    line(w.kinetics.S_per_s);
    for (int i = 0; i + 1 < w.classes.size(); ++i) {
      const double s = w.kinetics.S_per_s[static_cast<std::size_t>(i)] * 60;
      if (s > 0) {
        cairo_arc(cr, ax.X(w.classes.representative_m(i) * 1e6), ax.Y(s), 3, 0, 2 * M_PI);
        cairo_fill(cr);
      }
    }
    cairo_restore(cr);
  });
}

}  // namespace liftopt::app
