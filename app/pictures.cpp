#include "app/pictures.hpp"

#include <algorithm>
#include <array>
#include <cairo.h>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numeric>

#include "app/canvas.hpp"
#include "app/plot_axes.hpp"
#include "core/files.hpp"
#include "core/text.hpp"
#include "core/error.hpp"
#include "core/units.hpp"
#include "geometry/exposed.hpp"
#include "objectives/objective_table.hpp"

namespace liftopt::app {
namespace {

using core::Vec2;

struct Rgb {
  double r, g, b;
};

/// Blue (at rest) through cyan, green and yellow to red (fastest), t in [0, 1]: the colours of seed 003's speed
/// pictures (Figs 8-12: blue the dead zone, green the slow cascading zone, red the fast cataracting one).
Rgb speed_colour(double t) {
  static constexpr std::array<std::array<double, 4>, 6> stops = {{{0.0, 0.0, 0.0, 0.55},
                                                                   {0.125, 0.0, 0.0, 1.0},
                                                                   {0.375, 0.0, 1.0, 1.0},
                                                                   {0.625, 1.0, 1.0, 0.0},
                                                                   {0.875, 1.0, 0.0, 0.0},
                                                                   {1.0, 0.5, 0.0, 0.0}}};
  t = std::clamp(std::isfinite(t) ? t : 0.0, 0.0, 1.0);
  std::size_t k = 1;
  while (k + 1 < stops.size() && t > stops[k][0]) ++k;
  const auto& a = stops[k - 1];
  const auto& b = stops[k];
  const double f = (t - a[0]) / (b[0] - a[0]);
  return {a[1] + f * (b[1] - a[1]), a[2] + f * (b[2] - a[2]), a[3] + f * (b[3] - a[3])};
}

/// Maps a lifter's local frame (u along the shell, v radially inward; core/frame.hpp) to the mill plane for a
/// lifter whose centre line is at angle phi: p = (R - v) e_r + u e_t, a rotation, so CCW arcs stay CCW.
struct LifterPlacement {
  double R, c, s;
  LifterPlacement(double radius_m, double phi_rad) : R(radius_m), c(std::cos(phi_rad)), s(std::sin(phi_rad)) {}
  Vec2 operator()(const Vec2& q) const {
    const double r = R - q.y();
    return {r * c - q.x() * s, r * s + q.x() * c};
  }
};

/// Adds a closed outline, mapped by `place`, to the current path (user space must be y-up, so cairo_arc's
/// increasing angles run counter-clockwise as the outline's arcs do).
template <class Place>
void outline_path(cairo_t* cr, const geometry::Outline& o, const Place& place) {
  const std::size_t n = o.edges.size();
  if (n == 0) return;
  cairo_new_sub_path(cr);
  const Vec2 first = place(o.edges[0].start);
  cairo_move_to(cr, first.x(), first.y());
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2 a = place(o.edges[i].start), b = place(o.edges[(i + 1) % n].start);
    if (o.edges[i].arc_center) {
      const Vec2 c = place(*o.edges[i].arc_center);
      const double a0 = std::atan2(a.y() - c.y(), a.x() - c.x());
      double a1 = std::atan2(b.y() - c.y(), b.x() - c.x());
      while (a1 <= a0) a1 += 2 * core::pi;
      cairo_arc(cr, c.x(), c.y(), (a - c).norm(), a0, a1);
    } else {
      cairo_line_to(cr, b.x(), b.y());
    }
  }
  cairo_close_path(cr);
}

/// Fills and outlines the lifter paths that `add_paths` adds, clipped to the shell disc of radius R about `axis`,
/// so only the part above the shell shows, exactly.
template <class AddPaths>
void exposed_lifters(cairo_t* cr, const Vec2& axis, double R, double line_width, const AddPaths& add_paths) {
  cairo_save(cr);
  cairo_new_path(cr);
  cairo_arc(cr, axis.x(), axis.y(), R, 0, 2 * core::pi);
  cairo_clip(cr);
  add_paths();
  cairo_set_source_rgb(cr, 0.55, 0.55, 0.58);
  cairo_fill_preserve(cr);
  cairo_set_source_rgb(cr, 0.22, 0.22, 0.25);
  cairo_set_line_width(cr, line_width);
  cairo_stroke(cr);
  cairo_restore(cr);
}

/// Shell (a ring outside radius R) and lifters at mill angle `theta` (section at z), in y-up metres. The lifters
/// are clipped to the shell disc, so only their exposed part shows, exactly.
void draw_mill(cairo_t* cr, const geometry::MillGeometry& mill, double theta, double z_m, double px_m) {
  const double R = mill.radius_m();
  cairo_set_source_rgb(cr, 0.55, 0.55, 0.58);
  cairo_arc(cr, 0, 0, R * 1.045, 0, 2 * core::pi);
  cairo_fill(cr);
  cairo_set_source_rgb(cr, 0.97, 0.97, 0.97);
  cairo_arc(cr, 0, 0, R, 0, 2 * core::pi);
  cairo_fill(cr);
  for (const geometry::LifterLayout& L : mill.lifter_rows) {
    if (L.count <= 0) continue;
    const geometry::Outline o = geometry::profile_outline(L.profile);
    const double twist = L.is_helical() ? 2 * core::pi * z_m / L.helical_pitch_m : 0;
    exposed_lifters(cr, Vec2(0, 0), R, px_m, [&] {
      for (int j = 0; j < L.count; ++j)
        outline_path(cr, o, LifterPlacement(R, L.first_lifter_angle_rad + theta + twist + 2 * core::pi * j / L.count));
    });
  }
  cairo_set_source_rgb(cr, 0.25, 0.25, 0.28);
  cairo_set_line_width(cr, 1.0 * px_m);
  cairo_arc(cr, 0, 0, R, 0, 2 * core::pi);
  cairo_stroke(cr);
}

/// A counter-clockwise arrow just outside the shell, from angle a0 to a1 (y-up metres): the sense of rotation.
void rotation_arrow(cairo_t* cr, double radius, double a0, double a1, double px_m) {
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  cairo_set_line_width(cr, 2 * px_m);
  cairo_arc(cr, 0, 0, radius, a0, a1);
  cairo_stroke(cr);
  const Vec2 tip(radius * std::cos(a1), radius * std::sin(a1)), along(-std::sin(a1), std::cos(a1)), out(std::cos(a1), std::sin(a1));
  const double h = 10 * px_m;
  const Vec2 p1 = tip - h * along + 0.5 * h * out, p2 = tip - h * along - 0.5 * h * out;
  cairo_move_to(cr, tip.x(), tip.y());
  cairo_line_to(cr, p1.x(), p1.y());
  cairo_line_to(cr, p2.x(), p2.y());
  cairo_close_path(cr);
  cairo_fill(cr);
}

/// Vertical colour bar at (x, y) of w x h px, 0 at the bottom, `max` at the top, labelled.
void colour_bar(cairo_t* cr, double x, double y, double w, double h, double max, const std::string& label) {
  const int steps = 128;
  for (int i = 0; i < steps; ++i) {
    const Rgb c = speed_colour((i + 0.5) / steps);
    cairo_set_source_rgb(cr, c.r, c.g, c.b);
    cairo_rectangle(cr, x, y + h - h * (i + 1) / steps, w, h / steps + 0.5);
    cairo_fill(cr);
  }
  cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
  cairo_set_line_width(cr, 1);
  cairo_rectangle(cr, x, y, w, h);
  cairo_stroke(cr);
  for (double t : nice_ticks(0, max)) {
    const double ty = y + h - t / max * h;
    cairo_move_to(cr, x + w, ty);
    cairo_line_to(cr, x + w + 4, ty);
    cairo_stroke(cr);
    draw_text(cr, x + w + 7, ty, tick_text(t), 11, 0, 0.5);
  }
  draw_text(cr, x + w / 2, y - 10, label, 12, 0.5, 1);
}

/// Dimension line with arrow heads from a to b (device px), its label text_offset_px to the side (left of a->b
/// for a positive offset in device coordinates), turned upright along a vertical line.
void dimension(cairo_t* cr, Vec2 a, Vec2 b, const std::string& label, double text_offset_px) {
  cairo_set_source_rgb(cr, 0.05, 0.2, 0.6);
  cairo_set_line_width(cr, 1.2);
  cairo_move_to(cr, a.x(), a.y());
  cairo_line_to(cr, b.x(), b.y());
  cairo_stroke(cr);
  const Vec2 d = (b - a).normalized(), n(-d.y(), d.x());
  for (const auto& [tip, dir] : {std::pair{a, d}, std::pair{b, Vec2(-d)}}) {
    const Vec2 p1 = tip + 9 * dir + 3.5 * n, p2 = tip + 9 * dir - 3.5 * n;
    cairo_move_to(cr, tip.x(), tip.y());
    cairo_line_to(cr, p1.x(), p1.y());
    cairo_line_to(cr, p2.x(), p2.y());
    cairo_close_path(cr);
    cairo_fill(cr);
  }
  const Vec2 m = 0.5 * (a + b) + text_offset_px * n;
  const bool vertical = std::abs(d.y()) > std::abs(d.x());
  draw_text(cr, m.x(), m.y(), label, 13, 0.5, 0.5, vertical);
}

double speed_m_s(const dem::ParticleState& q) {
  return std::sqrt(double(q.vx_m_s) * q.vx_m_s + double(q.vy_m_s) * q.vy_m_s + double(q.vz_m_s) * q.vz_m_s);
}

std::string mm(double m) { return core::format_general(m * 1e3, 4) + " mm"; }  // 5000 mm, not 5e+03
std::string deg(double rad) { return core::format_number(core::rad_to_deg(rad), 3) + "°"; }

}  // namespace

std::vector<std::string> frame_paths(const std::string& path, int n) {
  if (n <= 1) return {path};
  namespace fs = std::filesystem;
  const fs::path p(path);
  std::vector<std::string> out;
  for (int k = 0; k < n; ++k) {
    char index[32];
    std::snprintf(index, sizeof index, "-%03d", k);
    out.push_back((p.parent_path() / (p.stem().string() + index + p.extension().string())).string());
  }
  return out;
}

double speed_scale_max_m_s(const std::vector<dem::Snapshot>& frames) {
  double v = 0;
  for (const dem::Snapshot& s : frames)
    for (const dem::ParticleState& q : s.particles) v = std::max(v, speed_m_s(q));
  return nice_ceil(v);
}

void write_snapshot_picture(const std::string& path, const geometry::MillGeometry& mill, const dem::Snapshot& snap,
                            const SnapshotCaption& caption) {
  const double W = snapshot_width_px, H = snapshot_height_px;
  write_picture(path, snapshot_width_px, snapshot_height_px, [&](cairo_t* cr) {
    const double R = mill.radius_m();
    const double top = 62, side = H - top - 24;  // square drawing area for the mill
    const double cx = 24 + side / 2, cy = top + side / 2;
    const double scale = side / 2 / (R * 1.12);  // px per m; the ring and the arrow fit inside
    const double px_m = 1 / scale;
    double fastest = 0;
    cairo_save(cr);
    cairo_translate(cr, cx, cy);
    cairo_scale(cr, scale, -scale);  // y-up metres, the frame of core/frame.hpp seen from +z
    draw_mill(cr, mill, snap.mill_angle_rad, mill.length_m / 2, px_m);
    rotation_arrow(cr, R * 1.085, core::deg_to_rad(60), core::deg_to_rad(100), px_m);
    // Nearest (largest z) last, so the picture shows what a viewer on +z sees.
    std::vector<std::size_t> order(snap.particles.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return snap.particles[a].z_m < snap.particles[b].z_m; });
    cairo_set_line_width(cr, 0.6 * px_m);
    for (std::size_t i : order) {
      const dem::ParticleState& q = snap.particles[i];
      const double v = speed_m_s(q);
      fastest = std::max(fastest, v);
      const Rgb c = speed_colour(v / caption.speed_scale_max_m_s);
      cairo_new_path(cr);
      cairo_arc(cr, q.x_m, q.y_m, q.radius_m, 0, 2 * core::pi);
      cairo_set_source_rgb(cr, c.r, c.g, c.b);
      cairo_fill_preserve(cr);
      cairo_set_source_rgba(cr, 0.1, 0.1, 0.1, 0.8);
      cairo_stroke(cr);
    }
    cairo_restore(cr);
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    draw_text(cr, cx + R * 1.085 * scale * std::cos(core::deg_to_rad(80)) - 6, cy - R * 1.085 * scale * std::sin(core::deg_to_rad(80)) - 8,
              "mill turns", 11, 1, 1);
    draw_text(cr, W / 2, 12, caption.title, 16, 0.5, 0);
    draw_text(cr, W / 2, 36, caption.subtitle, 12, 0.5, 0);
    colour_bar(cr, W - 92, top + 50, 22, side - 120, caption.speed_scale_max_m_s, "speed (m/s)");
    draw_text(cr, W - 81, top + side - 50, "fastest", 11, 0.5, 0);  // seed 003 quotes each picture's top speed
    draw_text(cr, W - 81, top + side - 34, core::format_number(fastest, 3) + " m/s", 11, 0.5, 0);
  });
}

void write_time_series_plot(const std::string& path, const dem::RunRecord& run, const std::string& title) {
  write_picture(path, time_series_width_px, time_series_height_px, [&](cairo_t* cr) {
    const double W = time_series_width_px, H = time_series_height_px;
    const double t0 = run.spinup_time_s, t_end = run.spinup_time_s + run.measured_time_s;
    cairo_set_source_rgb(cr, 0, 0, 0);
    draw_text(cr, W / 2, 12, title, 15, 0.5, 0);
    struct Series {
      std::string label;
      double (*get)(const dem::Sample&);
      const dem::Estimate* mean;
      std::string unit;
    };
    // the two objectives the run records as time series, named and in units as the objective table has them
    const auto series_of = [&](std::string_view name, double (*get)(const dem::Sample&), const dem::Estimate* mean) {
      const objectives::ObjectiveInfo& k = objectives::objective(name);
      return Series{std::string(k.label) + " (" + std::string(k.unit) + ")", get, mean, std::string(k.unit)};
    };
    const std::array<Series, 2> series = {
        series_of("net_power", [](const dem::Sample& s) { return s.power_W; }, &run.net_power_W),
        series_of("kinetic_energy", [](const dem::Sample& s) { return s.kinetic_energy_J; }, &run.kinetic_energy_J)};
    const double left = 96, right = 24, top = 44, gap = 26, bottom = 62;
    const double ph = (H - top - bottom - gap) / 2;
    for (std::size_t k = 0; k < series.size(); ++k) {
      double lo = INFINITY, hi = -INFINITY;
      for (const dem::Sample& s : run.samples) lo = std::min(lo, series[k].get(s)), hi = std::max(hi, series[k].get(s));
      if (!std::isfinite(lo)) lo = 0, hi = 1;
      if (k == 1) lo = std::min(lo, 0.0);  // energies from zero: the level, not only its wiggle, is the message
      const AxisRange yr = padded_range(lo, hi);
      const Axes ax{left, top + k * (ph + gap), W - left - right, ph, 0, t_end > 0 ? t_end : 1, yr.lo, yr.hi};
      ax.draw(cr, k + 1 == series.size() ? "time since the mill started turning (s)" : "", series[k].label, k + 1 == series.size());
      cairo_save(cr);
      ax.clip(cr);
      // Spin-up: simulated but not sampled (RunRecord::samples start with the measured window).
      cairo_set_source_rgba(cr, 0.3, 0.45, 0.8, 0.16);
      cairo_rectangle(cr, ax.X(0), ax.y0, ax.X(t0) - ax.X(0), ax.h);
      cairo_fill(cr);
      cairo_set_source_rgb(cr, 0.1, 0.25, 0.6);
      cairo_set_line_width(cr, 1.3);
      bool first = true;
      for (const dem::Sample& s : run.samples) {
        const double x = ax.X(t0 + s.time_s), y = ax.Y(series[k].get(s));
        if (first) cairo_move_to(cr, x, y);
        else cairo_line_to(cr, x, y);
        first = false;
      }
      cairo_stroke(cr);
      if (std::isfinite(series[k].mean->mean)) {
        const double dash = 6;
        cairo_set_dash(cr, &dash, 1, 0);
        cairo_set_source_rgb(cr, 0.8, 0.15, 0.1);
        cairo_move_to(cr, ax.X(t0), ax.Y(series[k].mean->mean));
        cairo_line_to(cr, ax.X(t_end), ax.Y(series[k].mean->mean));
        cairo_stroke(cr);
        cairo_set_dash(cr, nullptr, 0, 0);
      }
      cairo_restore(cr);
      cairo_set_source_rgb(cr, 0.2, 0.3, 0.6);
      if (t0 > 0) draw_text(cr, ax.X(t0 / 2), ax.y0 + 8, "spin-up", 12, 0.5, 0), draw_text(cr, ax.X(t0 / 2), ax.y0 + 24, "(not sampled)", 11, 0.5, 0);
      cairo_set_source_rgb(cr, 0.8, 0.15, 0.1);
      draw_text(cr, ax.x0 + ax.w - 8, ax.y0 + 8,
                "window mean " + core::format_estimate(series[k].mean->mean, series[k].mean->stderr_, 4) + " " + series[k].unit, 12, 1, 0);
    }
  });
}

void write_collision_spectrum_plot(const std::string& path, const dem::RunRecord& run, const std::string& title,
                                   const std::vector<std::string>& material_names) {
  const dem::EnergyHistogram& h = run.collision_energy;
  write_picture(path, spectrum_width_px, spectrum_height_px, [&](cairo_t* cr) {
    const double W = spectrum_width_px, H = spectrum_height_px;
    const double per_s = run.measured_time_s > 0 ? 1 / run.measured_time_s : 0;
    int kmin = 1 << 30, kmax = -1;
    double rmin = INFINITY, rmax = 0;
    std::uint64_t total = 0;
    for (const auto& c : h.counts)
      for (std::size_t k = 0; k < c.size(); ++k)
        if (c[k] > 0) {
          kmin = std::min(kmin, static_cast<int>(k)), kmax = std::max(kmax, static_cast<int>(k));
          rmin = std::min(rmin, c[k] * per_s), rmax = std::max(rmax, c[k] * per_s);
          total += c[k];
        }
    cairo_set_source_rgb(cr, 0, 0, 0);
    draw_text(cr, W / 2, 12, title, 15, 0.5, 0);
    draw_text(cr, W / 2, 34, core::format_number(static_cast<double>(total), 6) + " collisions in the " + core::format_number(run.measured_time_s, 3) +
                                 " s window, " + std::to_string(h.bins_per_decade) + " bins per decade",
              12, 0.5, 0);
    if (kmax < 0 || !(rmax > 0)) {
      const Axes ax{96, 60, W - 96 - 170, H - 60 - 62, -12, 0, 0, 1, true, true};
      ax.draw(cr, "energy dissipated in one collision (J)", "collisions per second per bin (1/s)");
      draw_text(cr, ax.x0 + ax.w / 2, ax.y0 + ax.h / 2, "no collision finished in the measured window", 13, 0.5, 0.5);
      return;
    }
    const double xlo = std::log10(h.bin_lower_J(kmin)), xhi = std::log10(h.bin_lower_J(kmax + 1));
    const double ylo = std::floor(std::log10(rmin)) - 0.1, yhi = std::ceil(std::log10(rmax)) + 0.1;
    const Axes ax{96, 60, W - 96 - 170, H - 60 - 62, xlo, xhi, ylo, yhi, true, true};
    ax.draw(cr, "energy dissipated in one collision (J)", "collisions per second per bin (1/s)");
    // One series as a step line over the bins; empty bins drop to the bottom of the axes (log scale has no zero).
    const auto step_line = [&](const std::vector<std::uint64_t>& c) {
      cairo_move_to(cr, ax.X(h.bin_lower_J(kmin)), ax.y0 + ax.h);
      for (int k = kmin; k <= kmax; ++k) {
        const double rate = k < static_cast<int>(c.size()) ? c[k] * per_s : 0;
        const double y = rate > 0 ? ax.Y(rate) : ax.y0 + ax.h + 2;
        cairo_line_to(cr, ax.X(h.bin_lower_J(k)), y);
        cairo_line_to(cr, ax.X(h.bin_lower_J(k + 1)), y);
      }
      cairo_line_to(cr, ax.X(h.bin_lower_J(kmax + 1)), ax.y0 + ax.h + 2);
      cairo_stroke(cr);
    };
    static constexpr std::array<Rgb, dem::pair_kind_count> colours = {
        {{0.1, 0.3, 0.75}, {0.1, 0.6, 0.2}, {0.85, 0.3, 0.05}, {0.55, 0.2, 0.65}, {0.4, 0.4, 0.4}}};
    double legend_y = ax.y0 + 10;
    for (int kind = 0; kind < dem::pair_kind_count; ++kind) {
      const auto& c = h.counts[kind];
      std::uint64_t n = 0;
      for (auto x : c) n += x;
      if (n == 0) continue;
      cairo_save(cr);
      ax.clip(cr);
      cairo_set_source_rgb(cr, colours[kind].r, colours[kind].g, colours[kind].b);
      cairo_set_line_width(cr, 2);
      step_line(c);
      cairo_restore(cr);
      cairo_set_source_rgb(cr, colours[kind].r, colours[kind].g, colours[kind].b);
      cairo_rectangle(cr, ax.x0 + ax.w + 14, legend_y, 18, 4);
      cairo_fill(cr);
      cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
      std::string name(dem::pair_kind_names[kind]);
      std::replace(name.begin(), name.end(), '_', '-');
      draw_text(cr, ax.x0 + ax.w + 38, legend_y + 2, name, 12, 0, 0.5);
      draw_text(cr, ax.x0 + ax.w + 38, legend_y + 17, core::format_number(n * per_s, 3) + " /s", 11, 0, 0.5);
      legend_y += 40;
    }
    // Where the collisions are between more than one material pair: a dashed series per pair beside the pair
    // kinds' (the pairs' counts sum to the kinds' in every bin).
    std::vector<std::pair<std::string, const std::vector<std::uint64_t>*>> pairs;
    const int nm = h.material_count;
    for (int a = 0; a < nm; ++a)
      for (int b = a; b < nm; ++b) {
        const auto& c = h.counts_by_material_pair[static_cast<std::size_t>(a * nm + b)];
        if (std::any_of(c.begin(), c.end(), [](std::uint64_t x) { return x > 0; })) {
          const auto name = [&](int k) { return k < static_cast<int>(material_names.size()) ? material_names[k] : "material " + std::to_string(k); };
          pairs.emplace_back(name(a) + "/" + name(b), &c);
        }
      }
    static constexpr std::array<Rgb, 8> pair_colours = {{{0.0, 0.55, 0.6}, {0.75, 0.1, 0.35}, {0.5, 0.45, 0.0}, {0.2, 0.2, 0.9},
                                                         {0.9, 0.5, 0.0}, {0.3, 0.6, 0.3}, {0.45, 0.25, 0.1}, {0.6, 0.6, 0.6}}};
    if (pairs.size() > 1)
      for (std::size_t q = 0; q < pairs.size(); ++q) {
        const auto& c = *pairs[q].second;
        const Rgb col = pair_colours[q % pair_colours.size()];
        std::uint64_t n = 0;
        for (auto x : c) n += x;
        cairo_save(cr);
        ax.clip(cr);
        cairo_set_source_rgb(cr, col.r, col.g, col.b);
        cairo_set_line_width(cr, 1.5);
        const double dash = 5;
        cairo_set_dash(cr, &dash, 1, 0);
        step_line(c);
        cairo_restore(cr);
        cairo_set_source_rgb(cr, col.r, col.g, col.b);
        cairo_rectangle(cr, ax.x0 + ax.w + 14, legend_y, 5, 4);
        cairo_rectangle(cr, ax.x0 + ax.w + 24, legend_y, 5, 4);
        cairo_fill(cr);
        cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
        draw_text(cr, ax.x0 + ax.w + 38, legend_y + 2, pairs[q].first, 12, 0, 0.5);
        draw_text(cr, ax.x0 + ax.w + 38, legend_y + 17, core::format_number(n * per_s, 3) + " /s", 11, 0, 0.5);
        legend_y += 34;
      }
    if (h.lo_J > 0 && kmin == 0)
      draw_text(cr, ax.x0 + ax.w + 14, legend_y + 6, "first bin also holds < " + core::format_number(h.lo_J, 2) + " J", 10, 0, 0);
  });
}

void write_layout_picture(const std::string& path, const geometry::MillGeometry& mill, const geometry::MillProperties& p,
                          const std::string& title) {
  write_picture(path, layout_width_px, layout_height_px, [&](cairo_t* cr) {
    const double W = layout_width_px, H = layout_height_px;
    const double R = mill.radius_m();
    // The first row with lifters is dimensioned; a multi-row liner's other rows are listed and outlined over it.
    const geometry::LifterLayout* first_row = nullptr;
    for (const geometry::LifterLayout& row : mill.lifter_rows)
      if (row.count > 0 && !first_row) first_row = &row;
    const geometry::LifterLayout& L = first_row ? *first_row : mill.lifter_rows.front();
    const bool several = mill.lifter_rows.size() > 1;
    cairo_set_source_rgb(cr, 0, 0, 0);
    draw_text(cr, W / 2, 12, title, 15, 0.5, 0);
    // --- left: the whole mill in its own frame (angle 0), seen from +z
    const double top = 50, side = H - top - 20;
    const double cx = 20 + side / 2, cy = top + side / 2, scale = side / 2 / (R * 1.16), px_m = 1 / scale;
    cairo_save(cr);
    cairo_translate(cr, cx, cy);
    cairo_scale(cr, scale, -scale);
    draw_mill(cr, mill, 0, 0, px_m);
    rotation_arrow(cr, R * 1.09, core::deg_to_rad(60), core::deg_to_rad(100), px_m);
    cairo_restore(cr);
    dimension(cr, {cx - R * scale, cy}, {cx + R * scale, cy}, "D = " + mm(mill.diameter_m), -12);
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    draw_text(cr, cx + R * 1.09 * scale * std::cos(core::deg_to_rad(80)) - 6, cy - R * 1.09 * scale * std::sin(core::deg_to_rad(80)) - 8,
              "mill turns", 11, 1, 1);
    int number = 0;  // lifters are numbered row by row (the DEM's lifter loads use the same numbers)
    for (const geometry::LifterLayout& row : mill.lifter_rows)
      for (int j = 0; j < row.count; ++j) {
        const double a = row.first_lifter_angle_rad + 2 * core::pi * j / row.count;
        const double r = (R - geometry::profile_height_m(row.profile)) * scale - 16;
        draw_text(cr, cx + r * std::cos(a), cy - r * std::sin(a), std::to_string(++number), 12, 0.5, 0.5);
      }
    const double tx = 20 + side + 30;
    double ty = top + 10;
    auto line = [&](const std::string& s) {
      draw_text(cr, tx, ty, s, 13, 0, 0);
      ty += 20;
    };
    if (!first_row) {
      line("plain shell: no lifters");
      line("open cross-section " + core::format_number(p.open_area_m2 * 1e6, 4) + " mm²");
      return;
    }
    if (!several) {
      line(std::to_string(L.count) + " " + std::string(geometry::profile_name(L.profile)) + " lifters, " +
           deg(2 * core::pi / L.count) + " apart, " +
           (L.is_helical() ? "helical, pitch " + core::format_number(L.helical_pitch_m, 3) + " m" : std::string("straight")) +
           ", lifter 1 at " + deg(L.first_lifter_angle_rad));
      line("area above the shell " + core::format_number(p.exposed_area_m2 * 1e6, 4) + " mm² each; lifter area ratio " +
           core::format_number(100 * p.lifter_area_ratio, 3) + " %");
      line("bare shell between lifters " + mm(p.gap_at_shell_m) + " (arc)");
      line("face angles from radial (red): leading " + deg(p.leading_face_angle_rad) + ", trailing " + deg(p.trailing_face_angle_rad));
    } else {
      int first_number = 1;
      std::size_t k = 0;
      for (const geometry::LifterLayout& row : mill.lifter_rows) {
        if (row.count <= 0) continue;
        const geometry::LifterRowProperties& rp = p.rows[k++];
        line(row.shown_name() + ": " + std::to_string(row.count) + " " + std::string(geometry::profile_name(row.profile)) +
             " (" + std::to_string(first_number) + "-" + std::to_string(first_number + row.count - 1) + ") from " +
             deg(row.first_lifter_angle_rad) + ", h " + mm(rp.lifter_height_m) + ", w " + mm(rp.lifter_width_m) +
             ", face " + deg(rp.leading_face_angle_rad));
        first_number += row.count;
      }
      line(std::string(L.is_helical() ? "helical, pitch " + core::format_number(L.helical_pitch_m, 3) + " m" : "straight") +
           "; lifter area ratio " + core::format_number(100 * p.lifter_area_ratio, 3) + " %");
      line("narrowest bare shell between lifters " + mm(p.gap_at_shell_m) + " (arc)");
    }
    // --- right: one lifter enlarged, in its local frame (u right, v up: the lifter at the bottom of the mill,
    // moving to the right, so its leading face is on the right).
    const geometry::Outline o = geometry::profile_outline(L.profile);
    const double hgt = geometry::profile_height_m(L.profile), wid = geometry::profile_width_m(L.profile);
    double hgt_all = hgt, wid_all = wid;  // the enlargement fits every row's lifter
    for (const geometry::LifterLayout& row : mill.lifter_rows)
      if (row.count > 0)
        hgt_all = std::max(hgt_all, geometry::profile_height_m(row.profile)),
        wid_all = std::max(wid_all, geometry::profile_width_m(row.profile));
    const double bx = tx, by = ty + 20, bw = W - bx - 30, bh = H - by - 30;
    const double zoom = std::min(bw / (wid_all * 2.2), bh / (hgt_all * 2.4));
    const double ox = bx + bw / 2 - 0.1 * wid * zoom, oy = by + bh / 2 + 0.5 * hgt * zoom;  // device position of the local origin
    cairo_save(cr);
    cairo_rectangle(cr, bx, by, bw, bh);
    cairo_clip(cr);
    cairo_save(cr);
    cairo_translate(cr, ox, oy);
    cairo_scale(cr, zoom, -zoom);
    const double lw = 1 / zoom;
    // Shell below: everything outside the circle of radius R about the axis at (0, R).
    cairo_set_fill_rule(cr, CAIRO_FILL_RULE_EVEN_ODD);
    cairo_rectangle(cr, -bw / zoom, -bh / zoom, 2 * bw / zoom, 2 * bh / zoom);
    cairo_arc(cr, 0, R, R, 0, 2 * core::pi);
    cairo_set_source_rgb(cr, 0.8, 0.8, 0.82);
    cairo_fill(cr);
    cairo_set_fill_rule(cr, CAIRO_FILL_RULE_WINDING);
    exposed_lifters(cr, Vec2(0, R), R, 1.5 * lw, [&] { outline_path(cr, o, [](const Vec2& q) { return q; }); });
    // The buried sliver (below the shell surface) dashed, so the whole profile outline is visible.
    const double dash = 4 * lw;
    cairo_set_dash(cr, &dash, 1, 0);
    outline_path(cr, o, [](const Vec2& q) { return q; });
    cairo_set_source_rgb(cr, 0.35, 0.35, 0.38);
    cairo_set_line_width(cr, 0.8 * lw);
    cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0);
    cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
    cairo_set_line_width(cr, 1.2 * lw);
    cairo_arc(cr, 0, R, R, 0, 2 * core::pi);
    cairo_stroke(cr);
    // The other rows' lifters outlined in blue in the same frame, for comparison (a hi-lo liner's low bar).
    for (const geometry::LifterLayout& row : mill.lifter_rows) {
      if (row.count <= 0 || &row == &L) continue;
      outline_path(cr, geometry::profile_outline(row.profile), [](const Vec2& q) { return q; });
      cairo_set_source_rgb(cr, 0.1, 0.3, 0.8);
      cairo_set_line_width(cr, 1.5 * lw);
      cairo_stroke(cr);
    }
    cairo_restore(cr);
    auto D = [&](double u, double v) { return Vec2(ox + u * zoom, oy - v * zoom); };
    // The section's extent along u (a drawn polyline need not be centred on its centre line): vertices, and arcs
    // where they reach their circle's leftmost or rightmost point.
    double u_lo = o.edges.empty() ? 0 : o.edges.front().start.x(), u_hi = u_lo;
    for (std::size_t i = 0; i < o.edges.size(); ++i) {
      u_lo = std::min(u_lo, o.edges[i].start.x()), u_hi = std::max(u_hi, o.edges[i].start.x());
      if (!o.edges[i].arc_center) continue;
      const geometry::ArcSpan sp = geometry::arc_span(o, i);
      for (int q = -2; q <= 4; ++q)
        if (q * core::pi > sp.a0 && q * core::pi < sp.a1) {
          const double x = sp.center.x() + sp.radius * (q % 2 == 0 ? 1.0 : -1.0);
          u_lo = std::min(u_lo, x), u_hi = std::max(u_hi, x);
        }
    }
    // Width under the base, height beside the trailing side, face angle at the leading corner.
    cairo_set_source_rgba(cr, 0.05, 0.2, 0.6, 0.6);
    cairo_set_line_width(cr, 0.8);
    for (double u : {u_lo, u_hi}) {
      const Vec2 a = D(u, 0), b = D(u, -0.25 * hgt);
      cairo_move_to(cr, a.x(), a.y() + 3), cairo_line_to(cr, b.x(), b.y() - 6);
    }
    const double hx = u_lo - 0.35 * hgt;
    cairo_move_to(cr, D(0, hgt).x(), D(0, hgt).y()), cairo_line_to(cr, D(hx, hgt).x() - 6, D(hx, hgt).y());
    cairo_move_to(cr, D(u_lo, 0).x() - 3, D(0, 0).y()), cairo_line_to(cr, D(hx, 0).x() - 6, D(hx, 0).y());
    cairo_stroke(cr);
    dimension(cr, D(u_lo, -0.22 * hgt), D(u_hi, -0.22 * hgt), "w = " + mm(p.lifter_width_m), 14);
    dimension(cr, D(hx, 0), D(hx, hgt), "h = " + mm(p.lifter_height_m), -14);
    const geometry::ExposedBoundary ex = geometry::exposed_boundary(o, R);
    if (!ex.pieces.empty()) {
      // Radial reference at the leading corner (towards the axis at (0, R)) and the face chord at its angle.
      const Vec2 corner = ex.pieces.front().start;
      const Vec2 radial = (Vec2(0, R) - corner).normalized();
      const double a = p.leading_face_angle_rad;  // > 0 leaning towards the centre line (-u for the leading face)
      const Vec2 face(radial.x() * std::cos(a) - radial.y() * std::sin(a), radial.x() * std::sin(a) + radial.y() * std::cos(a));
      const Vec2 c = D(corner.x(), corner.y());
      const double len = 1.15 * hgt * zoom;
      const Vec2 rd(radial.x(), -radial.y()), fd(face.x(), -face.y());  // device directions (y down)
      cairo_set_source_rgb(cr, 0.8, 0.15, 0.1);
      cairo_set_line_width(cr, 1);
      const double dash_px = 5;
      cairo_set_dash(cr, &dash_px, 1, 0);
      cairo_move_to(cr, c.x(), c.y()), cairo_line_to(cr, c.x() + len * rd.x(), c.y() + len * rd.y());
      cairo_stroke(cr);
      cairo_set_dash(cr, nullptr, 0, 0);
      if (std::abs(a) > core::deg_to_rad(0.5)) {
        const double a0 = std::atan2(rd.y(), rd.x()), a1 = std::atan2(fd.y(), fd.x());
        cairo_new_path(cr);
        if (a1 < a0) cairo_arc_negative(cr, c.x(), c.y(), 0.6 * len, a0, a1);
        else cairo_arc(cr, c.x(), c.y(), 0.6 * len, a0, a1);
        cairo_stroke(cr);
      }
      draw_text(cr, c.x() + 10, c.y() - 0.75 * len, deg(p.leading_face_angle_rad), 13, 0, 0.5);
    }
    cairo_restore(cr);
    cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
    draw_text(cr, bx + bw / 2, by + bh + 6,
              several ? L.shown_name() + " lifter enlarged (x" + core::format_number(zoom / scale, 2) +
                            "), moving right; dashed: buried; blue: the other rows' lifters"
                      : "one lifter enlarged (x" + core::format_number(zoom / scale, 2) +
                            "), moving to the right; dashed: buried in the shell",
              11, 0.5, 0);
  });
}

}  // namespace liftopt::app
