#include "geometry/wall_query.hpp"

#include <algorithm>
#include <array>
#include <string>
#include <cmath>
#include <limits>

#include "core/error.hpp"
#include "core/units.hpp"
#include "geometry/exposed.hpp"

namespace liftopt::geometry {
namespace {

using core::Vec2;
using core::Vec3;
constexpr double inf = std::numeric_limits<double>::infinity();

// Capacity of the per-query scratch flags: a 100-step ladder has 202 edges.
constexpr int max_pieces = 256;

// atan2 with |error| < 1.1e-5 rad (odd minimax polynomial on [0, 1] plus octant folding). It only selects
// candidate lifters; every distance is then computed exactly, and the selection widens its window by
// angle_margin so the approximation can never drop a lifter that is within range.
inline double fast_atan2(double y, double x) {
  const double ax = std::abs(x), ay = std::abs(y);
  const double mx = std::max(ax, ay), mn = std::min(ax, ay);
  if (mx == 0) return 0;
  const double a = mn / mx, s = a * a;
  double r = ((-0.0464964749 * s + 0.15931422) * s - 0.327622764) * s * a + a;
  if (ay > ax) r = core::pi / 2 - r;
  if (x < 0) r = core::pi - r;
  return y < 0 ? -r : r;
}
constexpr double angle_margin = 1e-4;

// floor/ceil without a libm call (the window bounds are far inside the long range).
inline long floor_to_long(double x) {
  const long i = static_cast<long>(x);
  return i - (x < static_cast<double>(i));
}
inline long ceil_to_long(double x) {
  const long i = static_cast<long>(x);
  return i + (x > static_cast<double>(i));
}

}  // namespace

// One lifter row's tables: its lifters are numbered first .. first + n - 1 globally.
struct WallQueryRow {
  int first = 0;
  int n = 0;
  double spacing = 0;  // 2 pi / n
  double inv_spacing = 0;
  double phi0 = 0;
  bool helical = false;
  double k = 0;  // twist rate 2 pi / pitch, rad/m
  Outline outline;
  ExposedBoundary ex;
  double u_abs_max = 0;
  double box_u_min = 0, box_u_max = 0, box_v_min = 0, box_v_max = 0;  // bounding box of the whole outline
  std::vector<int> vertex_in_piece, vertex_out_piece;  // adjacent exposed pieces of each exposed vertex
  std::vector<double> cos_j, sin_j;  // straight: angle phi0 + j spacing; helical: j spacing (phase added per query)
};

struct WallQuery::Impl {
  double R = 0, L = 0;
  bool lids = true;
  std::vector<WallQueryRow> rows;  // rows with lifters only
};

namespace {

// Safeguarded Newton for the minimum of a smooth f on [lo, hi], starting at 0 (clamped). eval(s, f, f', f'').
// Newton steps that leave the bracket of the minimum are replaced by bisection; a bracket end that is a domain
// bound is tested once, so a minimum on the bound (a lid clamps z') is found without bisecting down to it.
template <class Eval>
double minimize_1d(Eval&& eval, double lo, double hi) {
  if (!(lo < hi)) return std::clamp(0.0, std::min(lo, hi), std::max(lo, hi));
  double s = std::clamp(0.0, lo, hi), a = lo, b = hi;
  double f, g, h;
  eval(s, f, g, h);
  bool lo_tested = false, hi_tested = false;
  for (int it = 0; it < 200; ++it) {
    if (g > 0)
      b = s;
    else if (g < 0)
      a = s;
    else
      return s;
    double sn = h > 0 ? s - g / h : (g > 0 ? a : b);
    if (!(sn > a && sn < b)) {
      if (sn <= a && a == lo && !lo_tested) {
        lo_tested = true;
        double fe, ge, he;
        eval(lo, fe, ge, he);
        if (ge >= 0) return lo;
      } else if (sn >= b && b == hi && !hi_tested) {
        hi_tested = true;
        double fe, ge, he;
        eval(hi, fe, ge, he);
        if (ge <= 0) return hi;
      }
      sn = 0.5 * (a + b);
    }
    // Newton converges quadratically (|error| ~ C step^2 with C ~ f''' / f'' of order 1e2 per metre here): once a
    // Newton step is below 1e-9 m the point it lands on is within ~1e-16 m of the minimum, and the distance,
    // being stationary there, is exact to rounding. Bisection steps stop at 1e-14 m.
    const bool newton = h > 0 && sn == s - g / h;
    if (std::abs(sn - s) < (newton ? 1e-9 : 1e-14) || b - a < 1e-14) return sn;
    s = sn;
    eval(s, f, g, h);
  }
  return s;
}

// The query point seen in one lifter's local frame at axial offset s from its own slice (helical lifters: the
// lifter section at z + s is rotated by k s). A = R - v = rho cos(alpha), B = u = rho sin(alpha).
// cos and sin of a small angle by Taylor series: the slices a helical feature is searched over are at most one
// range apart, so k s is nearly always small. Below 0.25 rad the first omitted terms (x^13 / 13!, x^14 / 14!) are
// under 3e-18; up to 0.5 rad two more terms keep them under 1e-17.
inline void small_sincos(double x, double& c, double& s) {
  const double ax = std::abs(x), x2 = x * x;
  if (ax == 0) {
    c = 1, s = 0;
  } else if (ax < 0.25) {
    s = x * (1 + x2 * (-1.0 / 6 + x2 * (1.0 / 120 + x2 * (-1.0 / 5040 + x2 * (1.0 / 362880 - x2 / 39916800.0)))));
    c = 1 + x2 * (-0.5 + x2 * (1.0 / 24 + x2 * (-1.0 / 720 + x2 * (1.0 / 40320 + x2 * (-1.0 / 3628800 +
        x2 / 479001600.0)))));
  } else if (ax <= 0.5) {
    s = x * (1 + x2 * (-1.0 / 6 + x2 * (1.0 / 120 + x2 * (-1.0 / 5040 + x2 * (1.0 / 362880 + x2 * (-1.0 / 39916800 +
        x2 * (1.0 / 6227020800 - x2 / 1307674368000.0)))))));
    c = 1 + x2 * (-0.5 + x2 * (1.0 / 24 + x2 * (-1.0 / 720 + x2 * (1.0 / 40320 + x2 * (-1.0 / 3628800 +
        x2 * (1.0 / 479001600 + x2 * (-1.0 / 87178291200 + x2 / 20922789888000.0)))))));
  } else {
    c = std::cos(x);
    s = std::sin(x);
  }
}

struct SlicePoint {
  double A0, B0, R, k;
  void at(double s, Vec2& q, Vec2& dq, Vec2& ddq, double& cks, double& sks) const {
    small_sincos(k * s, cks, sks);
    const double As = A0 * cks + B0 * sks, Bs = B0 * cks - A0 * sks;
    q = Vec2(Bs, R - As);
    dq = -k * Vec2(As, Bs);
    ddq = k * k * Vec2(-Bs, As);
  }
};

// Local (u, v) on the lifter whose centre line is at (c, s) -> mill frame.
inline Vec3 to_mill(double R, double c, double s, const Vec2& f, double z) {
  const double r = R - f.y();
  return Vec3(r * c - f.x() * s, r * s + f.x() * c, z);
}
inline Vec3 dir_to_mill(double c, double s, const Vec2& n) {
  return Vec3(-n.x() * s - n.y() * c, n.x() * c - n.y() * s, 0);
}

constexpr unsigned char beyond_end = 1, before_start = 2;

// Contacts with one lifter. Straight: everything in the slice z. Helical: each feature's distance is the exact
// min over s of [in-slice distance^2 + s^2]; the Voronoi tests are made in the slice of that minimum.
template <bool Helical, class Sink>
void lifter_contacts(const WallQuery::Impl& mill, const WallQueryRow& m, int index, double c, double s, const Vec3& p,
                     double range, Sink&& sink) {
  const double A = p.x() * c + p.y() * s, B = -p.x() * s + p.y() * c;
  const Vec2 q0(B, mill.R - A);
  // A helical feature within range lies at |s| < range, where the slice point has moved by at most rho k range.
  const double rho = std::sqrt(A * A + B * B);
  const double infl = Helical ? range * (1 + std::abs(m.k) * rho) : range;
  // The slice point moves at most rho |k| per metre of s, so a feature at in-slice distance d0 (s = 0) is at
  // least d0 / sqrt(1 + (rho k)^2) away in 3D: features beyond range by that bound are skipped.
  [[maybe_unused]] const double lb_scale = 1 / std::sqrt(1 + m.k * m.k * rho * rho);
  if (q0.x() < m.ex.u_min - infl || q0.x() > m.ex.u_max + infl || q0.y() > m.ex.v_max + infl ||
      q0.y() < m.ex.v_min - infl)
    return;
  // Most points near a lifter are beside or above it: the section's bounding box settles those without the
  // crossing test.
  const bool inside = q0.x() >= m.box_u_min && q0.x() <= m.box_u_max && q0.y() >= m.box_v_min &&
                      q0.y() <= m.box_v_max && outline_contains(m.outline, q0);
  double lo = -inf, hi = inf;
  if constexpr (Helical) {
    if (mill.lids) lo = -p.z(), hi = mill.L - p.z();
    if (!inside) lo = std::max(lo, -range), hi = std::min(hi, range);
  }
  const SlicePoint sp{A, B, mill.R, m.k};

  // Emits a contact whose closest point is local foot f in the slice at offset ss (rotation cks, sks).
  auto emit = [&](int feature, double gap, const Vec2& f, const Vec2& n_local, double ss, double cks, double sks) {
    WallContact w;
    w.kind = WallKind::lifter;
    w.index = index;
    w.feature = feature;
    w.gap_m = gap;
    const double cc = c * cks - s * sks, sc = s * cks + c * sks;  // lifter angle at z + ss
    w.point_m = to_mill(mill.R, cc, sc, f, p.z() + ss);
    w.normal = dir_to_mill(cc, sc, n_local);  // straight: exact; helical on the surface: in-slice normal
    if constexpr (Helical) {
      const Vec3 d = p - w.point_m;
      const double dn = d.norm();
      if (dn > 1e-13) w.normal = (gap < 0 ? -1.0 : 1.0) * d / dn;
    }
    sink(w);
  };

  double best_gap = inf;  // inside the solid: only the nearest exposed feature is reported
  Vec2 best_f, best_n;
  double best_s = 0, best_c = 1, best_sn = 0;
  int best_feature = 0;
  std::array<unsigned char, max_pieces> flags;
  const int np = static_cast<int>(m.ex.pieces.size());

  for (int i = 0; i < np; ++i) {
    const ExposedPiece& pc = m.ex.pieces[i];
    double ss = 0, cks = 1, sks = 0;
    Vec2 q = q0, dq, ddq;
    if constexpr (Helical) {
      if (!inside) {
        double d0;
        if (pc.is_arc) {
          d0 = std::min((q0 - pc.start).norm(), (q0 - pc.end).norm());
          double ang = std::atan2(q0.y() - pc.center.y(), q0.x() - pc.center.x());
          while (ang < pc.a0) ang += 2 * core::pi;
          if (ang <= pc.a1) d0 = std::abs((q0 - pc.center).norm() - pc.radius);
        } else {
          const double t = std::clamp((q0 - pc.origin).dot(pc.dir), pc.t0, pc.t1);
          d0 = (q0 - pc.origin - t * pc.dir).norm();
        }
        if (d0 * lb_scale >= range) {
          flags[i] = 0;  // too far for a contact; its corners are too (they lie on the piece)
          continue;
        }
      }
      // Distance to the supporting line/circle swept along the helix.
      const double D0 = pc.is_arc ? (q0 - pc.center).norm() - pc.radius : (q0 - pc.origin).dot(pc.normal);
      const double bound = std::abs(D0);
      ss = minimize_1d(
          [&](double x, double& f, double& g, double& h) {
            Vec2 qq, d1, d2;
            double cc, sc;
            sp.at(x, qq, d1, d2, cc, sc);
            double D, Dp, Dpp;
            if (pc.is_arc) {
              const Vec2 w = qq - pc.center;
              const double dl = std::max(w.norm(), 1e-300), wd = w.dot(d1);
              D = dl - pc.radius;
              Dp = wd / dl;
              Dpp = (d1.squaredNorm() + w.dot(d2)) / dl - wd * wd / (dl * dl * dl);
            } else {
              D = (qq - pc.origin).dot(pc.normal);
              Dp = d1.dot(pc.normal);
              Dpp = d2.dot(pc.normal);
            }
            f = D * D + x * x;
            g = 2 * D * Dp + 2 * x;
            h = 2 * Dp * Dp + 2 * D * Dpp + 2;
          },
          std::max(lo, -bound), std::min(hi, bound));
      sp.at(ss, q, dq, ddq, cks, sks);
    }
    Vec2 foot, n_local;
    double D;
    bool in;
    unsigned char fl = 0;
    if (!pc.is_arc) {
      const Vec2 d = q - pc.origin;
      const double t = d.dot(pc.dir);
      D = d.dot(pc.normal);
      in = t >= pc.t0 && t <= pc.t1;
      if (t > pc.t1) fl = beyond_end;
      if (t < pc.t0) fl = before_start;
      foot = pc.origin + t * pc.dir;
      n_local = pc.normal;
    } else {
      const Vec2 w = q - pc.center;
      const double dl = w.norm();
      D = dl - pc.radius;
      double a = std::atan2(w.y(), w.x());
      while (a < pc.a0) a += 2 * core::pi;
      while (a >= pc.a0 + 2 * core::pi) a -= 2 * core::pi;
      in = dl > 0 && a <= pc.a1;
      if (!in) fl = (a - pc.a1 < pc.a0 + 2 * core::pi - a) ? beyond_end : before_start;
      n_local = dl > 0 ? Vec2(w / dl) : Vec2(0, 1);
      foot = pc.center + pc.radius * n_local;
    }
    flags[i] = fl;
    if (!in) continue;
    const double gap = Helical ? std::copysign(std::sqrt(D * D + ss * ss), D) : D;
    if (!inside) {
      if (D >= 0 && gap < range) emit(i, gap, foot, n_local, ss, cks, sks);
    } else if (D <= 0 && -gap < best_gap) {
      best_gap = -gap, best_f = foot, best_n = n_local, best_s = ss, best_c = cks, best_sn = sks, best_feature = i;
    }
  }

  const int nv = static_cast<int>(m.ex.vertices.size());
  for (int i = 0; i < nv; ++i) {
    const ExposedVertex& vx = m.ex.vertices[i];
    if (!inside) {
      // A convex corner owns the points beyond the end of its incoming face and before its outgoing one.
      if (!vx.convex || !(flags[m.vertex_in_piece[i]] & beyond_end) || !(flags[m.vertex_out_piece[i]] & before_start))
        continue;
    }
    double ss = 0, cks = 1, sks = 0;
    Vec2 q = q0, dq, ddq;
    if constexpr (Helical) {
      const double bound = (q0 - vx.p).norm();
      if (!inside && bound * lb_scale >= range) continue;
      ss = minimize_1d(
          [&](double x, double& f, double& g, double& h) {
            Vec2 qq, d1, d2;
            double cc, sc;
            sp.at(x, qq, d1, d2, cc, sc);
            const Vec2 w = qq - vx.p;
            f = w.squaredNorm() + x * x;
            g = 2 * w.dot(d1) + 2 * x;
            h = 2 * (d1.squaredNorm() + w.dot(d2)) + 2;
          },
          std::max(lo, -bound), std::min(hi, bound));
      sp.at(ss, q, dq, ddq, cks, sks);
    }
    const Vec2 d = q - vx.p;
    const double dist = Helical ? std::sqrt(d.squaredNorm() + ss * ss) : d.norm();
    const double dl = d.norm();
    // On the corner itself the normal bisects the two faces' outward normals.
    const Vec2 bis = Vec2(vx.t_in.y() + vx.t_out.y(), -vx.t_in.x() - vx.t_out.x()).normalized();
    if (!inside) {
      if (dist < range) emit(np + i, dist, vx.p, dl > 0 ? Vec2(d / dl) : bis, ss, cks, sks);
    } else if (dist < best_gap) {
      best_gap = dist, best_f = vx.p, best_n = dl > 0 ? Vec2(-d / dl) : bis, best_s = ss, best_c = cks,
      best_sn = sks, best_feature = np + i;
    }
  }
  if (inside && best_gap < inf) emit(best_feature, -best_gap, best_f, best_n, best_s, best_c, best_sn);
}

template <class Sink>
void shell_and_lids(const WallQuery::Impl& m, const Vec3& p, double rho, double range, Sink&& sink);
template <class Sink>
void lifter_contacts_all(const WallQuery::Impl& m, const Vec3& p, double rho, double range, bool every_lifter,
                         Sink&& sink);

template <class Sink>
void all_contacts(const WallQuery::Impl& m, const Vec3& p, double range, bool every_lifter, Sink&& sink) {
  if (!std::isfinite(p.x() + p.y() + p.z())) return;  // a NaN ball is the DEM's to report, not a wall contact
  const double rho = std::sqrt(p.x() * p.x() + p.y() * p.y());
  shell_and_lids(m, p, rho, range, sink);
  lifter_contacts_all(m, p, rho, range, every_lifter, sink);
}

template <class Sink>
void shell_and_lids(const WallQuery::Impl& m, const Vec3& p, double rho, double range, Sink&& sink) {
  {
    WallContact w;
    w.kind = WallKind::shell;
    w.index = 0;
    w.gap_m = m.R - rho;
    if (w.gap_m < range) {
      // On the axis every direction is as near; pick +x so the normal stays a unit vector.
      const Vec2 e = rho > 0 ? Vec2(p.x() / rho, p.y() / rho) : Vec2(1, 0);
      w.normal = Vec3(-e.x(), -e.y(), 0);
      w.point_m = Vec3(m.R * e.x(), m.R * e.y(), p.z());
      sink(w);
    }
  }
  if (m.lids) {
    if (p.z() < range) {
      WallContact w;
      w.kind = WallKind::lid;
      w.index = 0;
      w.gap_m = p.z();
      w.normal = Vec3(0, 0, 1);
      w.point_m = Vec3(p.x(), p.y(), 0);
      sink(w);
    }
    if (m.L - p.z() < range) {
      WallContact w;
      w.kind = WallKind::lid;
      w.index = 1;
      w.gap_m = m.L - p.z();
      w.normal = Vec3(0, 0, -1);
      w.point_m = Vec3(p.x(), p.y(), m.L);
      sink(w);
    }
  }
}

// One row's lifters near p: only those whose angular window holds p (O(1) per row).
template <class Sink>
void row_contacts(const WallQuery::Impl& mill, const WallQueryRow& m, const Vec3& p, double rho, double range,
                  bool every_lifter, Sink&& sink) {
  if (m.n == 0 || m.ex.pieces.empty()) return;
  // v = R - rho cos(alpha) >= R - rho in every slice, and no feature lies above v_max.
  if (rho < mill.R - m.ex.v_max - range) return;

  const double phase = m.phi0 + m.k * p.z();
  double cp = 1, sp = 0;
  if (m.helical) cp = std::cos(phase), sp = std::sin(phase);
  auto visit = [&](int j) {
    if (m.helical) {
      const double c = cp * m.cos_j[j] - sp * m.sin_j[j], s = sp * m.cos_j[j] + cp * m.sin_j[j];
      lifter_contacts<true>(mill, m, m.first + j, c, s, p, range, sink);
    } else {
      lifter_contacts<false>(mill, m, m.first + j, m.cos_j[j], m.sin_j[j], p, range, sink);
    }
  };
  const double denom = mill.R - m.ex.v_max - range;
  bool all = every_lifter || !(denom > 0);
  long jlo = 0, jhi = 0;
  if (!all) {
    // Any point within range of a lifter's features lies in its inflated box |u| <= u_abs_max + range,
    // R - v >= denom > 0, so its angle from the lifter's centre line is at most atan(x) <= x for
    // x = (u_abs_max + range) / denom (the bound saves an atan where x is small, as it is for real mills).
    const double x = (m.u_abs_max + range) / denom;
    const double beta = (x <= 0.5 ? x : fast_atan2(m.u_abs_max + range, denom)) + angle_margin +
                        std::abs(m.k) * range;
    const double theta = fast_atan2(p.y(), p.x());
    jlo = ceil_to_long((theta - beta - phase) * m.inv_spacing);
    jhi = floor_to_long((theta + beta - phase) * m.inv_spacing);
    all = beta >= core::pi || jhi - jlo + 1 >= m.n;
  }
  if (all) {
    for (int j = 0; j < m.n; ++j) visit(j);
    return;
  }
  long j = jlo % m.n;
  if (j < 0) j += m.n;
  for (long c = jlo; c <= jhi; ++c) {
    visit(static_cast<int>(j));
    if (++j == m.n) j = 0;
  }
}

template <class Sink>
void lifter_contacts_all(const WallQuery::Impl& m, const Vec3& p, double rho, double range, bool every_lifter,
                         Sink&& sink) {
  for (const WallQueryRow& row : m.rows) row_contacts(m, row, p, rho, range, every_lifter, sink);
}

}  // namespace

WallQuery::WallQuery(const MillGeometry& mill) : mill_(mill) {
  std::vector<std::string> problems;
  if (!(std::isfinite(mill.diameter_m) && mill.diameter_m > 0))
    problems.push_back("wall query: diameter_m = " + std::to_string(mill.diameter_m) + " must be a finite length > 0");
  if (!(std::isfinite(mill.length_m) && mill.length_m > 0))
    problems.push_back("wall query: length_m = " + std::to_string(mill.length_m) + " must be a finite length > 0");
  for (const LifterLayout& row : mill.lifter_rows) {
    if (row.count <= 0) continue;
    const std::string key = row.key_prefix();
    for (auto& p : profile_problems(row.profile)) problems.push_back("wall query: " + key + p);
    if (std::isnan(row.helical_pitch_m) || row.helical_pitch_m == 0)
      problems.push_back("wall query: " + key + "helical_pitch_m must be nonzero (+inf = straight bars)");
    if (!std::isfinite(row.first_lifter_angle_rad))
      problems.push_back("wall query: " + key + "first_lifter_angle_rad must be finite");
  }
  if (!problems.empty()) throw core::InputError(problems);
  auto impl = std::make_shared<Impl>();
  Impl& mq = *impl;
  mq.R = mill.radius_m();
  mq.L = mill.length_m;
  mq.lids = !mill.periodic_axial;
  for (std::size_t r = 0; r < mill.lifter_rows.size(); ++r) {
    const LifterLayout& row = mill.lifter_rows[r];
    if (row.count <= 0) continue;
    WallQueryRow m;
    m.first = mill.first_lifter_index(r);
    m.n = row.count;
    m.phi0 = row.first_lifter_angle_rad;
    m.helical = row.is_helical();
    m.k = m.helical ? 2 * core::pi / row.helical_pitch_m : 0;
    m.spacing = 2 * core::pi / m.n;
    m.inv_spacing = 1 / m.spacing;
    m.outline = profile_outline(row.profile);
    m.ex = exposed_boundary(m.outline, mq.R);
    if (m.ex.pieces.size() > static_cast<std::size_t>(max_pieces))
      throw core::InputError("wall query: the " + row.shown_name() + " lifter section has " +
                             std::to_string(m.ex.pieces.size()) + " exposed faces (allowed: at most " +
                             std::to_string(max_pieces) + ")");
    m.u_abs_max = std::max(std::abs(m.ex.u_min), std::abs(m.ex.u_max));
    // Whole-section box: the vertices, widened by each arc's radius about its centre (conservative).
    m.box_u_min = m.box_v_min = inf;
    m.box_u_max = m.box_v_max = -inf;
    for (const OutlineEdge& e : m.outline.edges) {
      const double rr = e.arc_center ? (e.start - *e.arc_center).norm() : 0;
      const Vec2 c = e.arc_center ? *e.arc_center : e.start;
      m.box_u_min = std::min({m.box_u_min, e.start.x(), c.x() - rr});
      m.box_u_max = std::max({m.box_u_max, e.start.x(), c.x() + rr});
      m.box_v_min = std::min({m.box_v_min, e.start.y(), c.y() - rr});
      m.box_v_max = std::max({m.box_v_max, e.start.y(), c.y() + rr});
    }
    for (const ExposedVertex& v : m.ex.vertices) {
      int in = 0, out = 0;
      double din = inf, dout = inf;
      for (int i = 0; i < static_cast<int>(m.ex.pieces.size()); ++i) {
        const double a = (m.ex.pieces[i].end - v.p).norm(), b = (m.ex.pieces[i].start - v.p).norm();
        if (a < din) din = a, in = i;
        if (b < dout) dout = b, out = i;
      }
      m.vertex_in_piece.push_back(in);
      m.vertex_out_piece.push_back(out);
    }
    for (int j = 0; j < m.n; ++j) {
      const double a = (m.helical ? 0.0 : m.phi0) + j * m.spacing;
      m.cos_j.push_back(std::cos(a));
      m.sin_j.push_back(std::sin(a));
    }
    mq.rows.push_back(std::move(m));
  }
  impl_ = std::move(impl);
}

void WallQuery::query(const Vec3& p, double range_m, WallContacts& out) const {
  out.count = 0;
  const Impl& m = *impl_;
  if (!std::isfinite(p.x() + p.y() + p.z())) return;  // a NaN ball is the DEM's to report, not a wall contact
  // Shell and lids without branches (random points would mispredict them): each is written to the next slot
  // and kept by advancing the count only when it is in range.
  const double rho = std::sqrt(p.x() * p.x() + p.y() * p.y());
  {
    WallContact& w = out.items[0];
    const double inv = rho > 0 ? 1 / rho : 0;
    // On the axis every direction is as near; pick +x so the normal stays a unit vector.
    const double ex = rho > 0 ? p.x() * inv : 1, ey = p.y() * inv;
    w.kind = WallKind::shell;
    w.index = 0;
    w.feature = 0;
    w.gap_m = m.R - rho;
    w.normal = Vec3(-ex, -ey, 0);
    w.point_m = Vec3(m.R * ex, m.R * ey, p.z());
    out.count = w.gap_m < range_m;
  }
  if (m.lids) {
    WallContact& a = out.items[out.count];
    a.kind = WallKind::lid;
    a.index = 0;
    a.feature = 0;
    a.gap_m = p.z();
    a.normal = Vec3(0, 0, 1);
    a.point_m = Vec3(p.x(), p.y(), 0);
    out.count += a.gap_m < range_m;
    WallContact& b = out.items[out.count];
    b.kind = WallKind::lid;
    b.index = 1;
    b.feature = 0;
    b.gap_m = m.L - p.z();
    b.normal = Vec3(0, 0, -1);
    b.point_m = Vec3(p.x(), p.y(), m.L);
    out.count += b.gap_m < range_m;
  }
  lifter_contacts_all(m, p, rho, range_m, false, [&](const WallContact& w) {
    if (out.count < max_wall_contacts) {
      out.items[out.count++] = w;
      return;
    }
    // Full: keep the nearest max_wall_contacts features.
    int worst = 0;
    for (int i = 1; i < out.count; ++i)
      if (out.items[i].gap_m > out.items[worst].gap_m) worst = i;
    if (w.gap_m < out.items[worst].gap_m) out.items[worst] = w;
  });
}

WallContact WallQuery::nearest(const Vec3& p) const {
  WallContact best;
  best.gap_m = inf;
  all_contacts(*impl_, p, inf, true, [&](const WallContact& w) {
    if (w.gap_m < best.gap_m) best = w;
  });
  return best;
}

}  // namespace liftopt::geometry
