#include "objectives/trajectory.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "core/error.hpp"
#include "core/text.hpp"
#include "core/units.hpp"
#include "objectives/empirical_power.hpp"

namespace liftopt::objectives {
namespace {

using core::Vec2;
constexpr double nan = std::numeric_limits<double>::quiet_NaN();
constexpr double two_pi = 2.0 * core::pi;

Vec2 rotate(const Vec2& a, double angle_rad) {
  const double c = std::cos(angle_rad), s = std::sin(angle_rad);
  return {c * a.x() - s * a.y(), s * a.x() + c * a.y()};
}
Vec2 z_cross(const Vec2& a) { return {-a.y(), a.x()}; }  // (0,0,1) x a
double wrap_0_2pi(double a) {
  a = std::fmod(a, two_pi);
  return a < 0 ? a + two_pi : a;
}

std::string fmt_double(double x) { return core::format_general(x, 6); }

// ---- CVODE, owned RAII; one instance per phase (the phases differ in dimension and root functions) ----------

class Cvode {
 public:
  Cvode(SUNContext ctx, int n, CVRhsFn rhs, void* user, double t0, const double* y0, double rtol, double atol)
  {
    y_ = N_VNew_Serial(n, ctx);
    std::copy(y0, y0 + n, N_VGetArrayPointer(y_));
    // The forces are smooth and non-stiff (time scales all ~ 1/omega): Adams with fixed-point iteration,
    // no Jacobian needed.
    mem_ = CVodeCreate(CV_ADAMS, ctx);
    check(mem_ ? CV_SUCCESS : CV_MEM_FAIL, "CVodeCreate");
    check(CVodeInit(mem_, rhs, t0, y_), "CVodeInit");
    check(CVodeSStolerances(mem_, rtol, atol), "CVodeSStolerances");
    check(CVodeSetUserData(mem_, user), "CVodeSetUserData");
    check(CVodeSetMaxNumSteps(mem_, 200000), "CVodeSetMaxNumSteps");
    nls_ = SUNNonlinSol_FixedPoint(y_, 0, ctx);
    check(CVodeSetNonlinearSolver(mem_, nls_), "CVodeSetNonlinearSolver");
  }
  Cvode(const Cvode&) = delete;
  Cvode& operator=(const Cvode&) = delete;
  ~Cvode() {
    CVodeFree(&mem_);
    SUNNonlinSolFree(nls_);
    N_VDestroy(y_);
  }

  void set_roots(int count, CVRootFn g, int* directions) {
    check(CVodeRootInit(mem_, count, g), "CVodeRootInit");
    if (count > 0) check(CVodeSetRootDirection(mem_, directions), "CVodeSetRootDirection");
    check(CVodeSetNoInactiveRootWarn(mem_), "CVodeSetNoInactiveRootWarn");
    roots_ = count;
  }
  void set_stop_time(double t) { check(CVodeSetStopTime(mem_, t), "CVodeSetStopTime"); }
  void set_max_step(double h) { check(CVodeSetMaxStep(mem_, h), "CVodeSetMaxStep"); }

  /// Advances towards tout; returns true if a root stopped it (then root_found(i) tells which).
  bool advance(double tout) {
    const int flag = CVode(mem_, tout, y_, &t_, CV_NORMAL);
    if (flag < 0) check(flag, "CVode");
    if (flag == CV_ROOT_RETURN) {
      found_.assign(static_cast<std::size_t>(roots_), 0);
      check(CVodeGetRootInfo(mem_, found_.data()), "CVodeGetRootInfo");
      return true;
    }
    return false;
  }
  bool root_found(int i) const { return i < static_cast<int>(found_.size()) && found_[static_cast<std::size_t>(i)] != 0; }
  double t() const { return t_; }
  double y(int i) const { return N_VGetArrayPointer(y_)[i]; }
  long steps() const {
    long n = 0;
    CVodeGetNumSteps(mem_, &n);
    return n;
  }

 private:
  static void check(int flag, const char* what) {
    if (flag < 0) throw core::RunError(std::string("trajectory: ") + what + " failed (CVODE flag " + std::to_string(flag) + ")");
  }
  int roots_ = 0;
  N_Vector y_ = nullptr;
  void* mem_ = nullptr;
  SUNNonlinearSolver nls_ = nullptr;
  std::vector<int> found_;
  double t_ = 0;
};

struct SunContext {
  SUNContext ctx = nullptr;
  SunContext() {
    if (SUNContext_Create(nullptr, &ctx) != 0) throw core::RunError("trajectory: SUNContext_Create failed");
  }
  ~SunContext() { SUNContext_Free(&ctx); }
  SunContext(const SunContext&) = delete;
  SunContext& operator=(const SunContext&) = delete;
};

// ---- the lifter path: where the ball centre may slide in the mill frame ------------------------------------
//
// Lifter local frame (core/frame.hpp): u along the shell in the direction of rotation, v radially inward from
// the lifter's foot B, which sits at mill angle 0, so local (u, v) is the mill point (R - v, u). The ball
// centre, kept at distance r from the lifter, moves on the lifter's offset: first the leading face offset by r
// (a straight segment from the shell corner to the tip), then an arc of radius r around the tip edge T until
// the contact normal points radially inward (the ball is then on top of the lifter and rolls back).

struct PathPoint {
  Vec2 p;        // mill frame position of the ball centre
  Vec2 tangent;  // unit, direction of increasing s (inward along the face, then over the tip)
  Vec2 normal;   // unit, from the lifter towards the ball (the direction the contact pushes)
  double curvature_normal = 0;  // d(tangent)/ds . normal: 0 on the face, -1/r on the tip arc
};

class LifterPath {
 public:
  LifterPath(double R, double r, double h, double alpha) : R_(R), r_(r), alpha_(alpha) {
    tip_ = {-h * std::tan(alpha), h};
    const double t_end = h / std::cos(alpha);
    // Offset face point at parameter t: (r cos a - t sin a, r sin a + t cos a); it touches the shell circle
    // R - r where t^2 - 2 R cos(a) t + 2 R r (1 - sin a) = 0 (smaller root: the corner).
    const double disc = R * R * std::cos(alpha) * std::cos(alpha) - 2 * R * r * (1 - std::sin(alpha));
    const double t_c = disc >= 0 ? R * std::cos(alpha) - std::sqrt(disc) : std::numeric_limits<double>::infinity();
    if (t_c <= t_end) {
      face_t0_ = t_c;
      face_length_m_ = t_end - t_c;
      arc_phi0_ = alpha;
    } else {
      // The contact point on the face would be above the tip: the ball rests on the tip edge. Find the arc
      // angle where the arc meets the shell circle (outside at phi = alpha, inside at phi = pi/2).
      face_length_m_ = 0;
      double lo = alpha, hi = core::pi / 2;
      for (int i = 0; i < 200; ++i) {
        const double mid = 0.5 * (lo + hi);
        (outside_shell(arc_local(mid)) ? lo : hi) = mid;
      }
      arc_phi0_ = 0.5 * (lo + hi);
    }
    end_m_ = face_length_m_ + r * (core::pi / 2 - arc_phi0_);
  }

  double face_length_m() const { return face_length_m_; }
  double end_m() const { return end_m_; }
  bool ball_on_face() const { return face_length_m_ > 0; }

  PathPoint at(double s) const {
    if (s < face_length_m_) {
      const double t = face_t0_ + s, ca = std::cos(alpha_), sa = std::sin(alpha_);
      return {to_mill_point({r_ * ca - t * sa, r_ * sa + t * ca}), to_mill_vector({-sa, ca}), to_mill_vector({ca, sa}), 0.0};
    }
    const double phi = arc_phi0_ + (s - face_length_m_) / r_;
    return {to_mill_point(arc_local(phi)), to_mill_vector({-std::sin(phi), std::cos(phi)}),
            to_mill_vector({std::cos(phi), std::sin(phi)}), -1.0 / r_};
  }

 private:
  Vec2 arc_local(double phi) const { return tip_ + r_ * Vec2(std::cos(phi), std::sin(phi)); }
  bool outside_shell(const Vec2& local) const { return to_mill_point(local).norm() > R_ - r_; }
  Vec2 to_mill_point(const Vec2& uv) const { return {R_ - uv.y(), uv.x()}; }
  static Vec2 to_mill_vector(const Vec2& uv) { return {-uv.y(), uv.x()}; }

  double R_, r_, alpha_;
  Vec2 tip_;
  double face_t0_ = 0, face_length_m_ = 0, arc_phi0_ = 0, end_m_ = 0;
};

// ---- the model shared by all CVODE callbacks --------------------------------------------------------------

struct Model {
  const TrajectoryInput& in;
  double omega;     // rad/s
  double rho;       // R - r
  LifterPath path;  // unused on a smooth shell
  bool smooth;
  Model(const TrajectoryInput& input, double omega_rad_s, double rho_m, LifterPath lifter, bool smooth_shell)
      : in(input), omega(omega_rad_s), rho(rho_m), path(lifter), smooth(smooth_shell) {}
  // current phase
  double s = 0;               // stuck position (stuck phase)
  int direction = +1;         // intended sliding direction (sliding phase)
  double seg_lo = 0, seg_hi = 0;
  // charge chord: charge region is {P : m.P > c}; the ball touches it when m.P = c - r
  Vec2 chord_normal = Vec2::Zero();
  double chord_offset = 0;

  // Applied force per unit mass in the mill frame: gravity, centrifugal, Coriolis (rotating frame at omega).
  Vec2 force(double theta, const Vec2& p, const Vec2& w) const {
    const Vec2 gravity = rotate(Vec2(0, -in.gravity_m_s2), -theta);
    return gravity + omega * omega * p - 2 * omega * z_cross(w);
  }
  double lab_angle(double theta, const Vec2& p) const { return theta + std::atan2(p.y(), p.x()); }
  // At phi = 1 the shell's normal force omega^2 rho - g sin(theta) only touches zero at the top; rounding
  // (~1e-16 g) must not turn that tangency into a release. 1e-12 g moves a real release by < 1e-12 rad.
  double tangency_margin() const { return 1e-12 * in.gravity_m_s2; }
};

Model& model_of(void* user) { return *static_cast<Model*>(user); }

// Stuck phase (ball at rest in the mill frame): y = [theta].
int rhs_stuck(sunrealtype, N_Vector, N_Vector ydot, void* user) {
  N_VGetArrayPointer(ydot)[0] = model_of(user).omega;
  return 0;
}
void stuck_conditions(const Model& m, double theta, double* g) {
  if (m.smooth) {
    // Davis: held by shell friction without slip; N/m = omega^2 rho - g sin(angle) vanishes at sin = phi^2.
    const Vec2 p(m.rho, 0);
    g[0] = m.force(theta, p, Vec2::Zero()).dot(p.normalized()) + m.tangency_margin();
    return;
  }
  const PathPoint q = m.path.at(m.s);
  const Vec2 f = m.force(theta, q.p, Vec2::Zero());
  const double normal = -f.dot(q.normal);
  const double friction_capacity = m.in.friction * std::max(normal, 0.0);
  // Starts sliding along the lifter (inward, or back out; the shell blocks that at s = 0) when the force along
  // the path beats friction, and only while the lifter is pressed: an unpressed face guides nothing.
  g[0] = std::min(f.dot(q.tangent) - friction_capacity, normal);
  g[1] = m.s > 0 ? std::min(-f.dot(q.tangent) - friction_capacity, normal) : -1.0;
  // Leaves the lifter from rest: on the face when its normal force vanishes; in the corner only when neither
  // the lifter nor the shell is pressed any more (past the top, or off an undercut face). While the shell alone
  // is pressed the ball stays in the corner: shell friction holds it without slip, as on a smooth shell.
  g[2] = m.s > 0 ? normal : std::max(normal, f.dot(q.p.normalized()) + m.tangency_margin());
}
int roots_stuck(sunrealtype, N_Vector y, sunrealtype* g, void* user) {
  stuck_conditions(model_of(user), N_VGetArrayPointer(y)[0], g);
  return 0;
}

// Sliding phase: y = [theta, s, sdot].
double sliding_normal(const Model& m, double theta, double s, double sdot, Vec2* f_out, PathPoint* q_out) {
  const PathPoint q = m.path.at(s);
  const Vec2 f = m.force(theta, q.p, sdot * q.tangent);
  if (f_out) *f_out = f;
  if (q_out) *q_out = q;
  return q.curvature_normal * sdot * sdot - f.dot(q.normal);  // N/m from the normal component of Newton's law
}
int rhs_sliding(sunrealtype, N_Vector y, N_Vector ydot, void* user) {
  const Model& m = model_of(user);
  const double* v = N_VGetArrayPointer(y);
  double* d = N_VGetArrayPointer(ydot);
  Vec2 f;
  PathPoint q;
  const double normal = sliding_normal(m, v[0], v[1], v[2], &f, &q);
  const double sign = v[2] > 0 ? 1.0 : v[2] < 0 ? -1.0 : m.direction;
  d[0] = m.omega;
  d[1] = v[2];
  d[2] = f.dot(q.tangent) - sign * m.in.friction * std::max(normal, 0.0);
  return 0;
}
int roots_sliding(sunrealtype, N_Vector y, sunrealtype* g, void* user) {
  const Model& m = model_of(user);
  const double* v = N_VGetArrayPointer(y);
  g[0] = sliding_normal(m, v[0], v[1], v[2], nullptr, nullptr);  // release
  g[1] = v[2];                                                    // comes to rest
  g[2] = v[1] - m.seg_hi;                                         // end of segment, moving in
  g[3] = v[1] - m.seg_lo;                                         // start of segment, moving out
  return 0;
}

// Flight: y = [x, y, vx, vy] in the lab frame.
int rhs_flight(sunrealtype, N_Vector y, N_Vector ydot, void* user) {
  const Model& m = model_of(user);
  const double* v = N_VGetArrayPointer(y);
  double* d = N_VGetArrayPointer(ydot);
  d[0] = v[2];
  d[1] = v[3];
  d[2] = 0;
  d[3] = -m.in.gravity_m_s2;
  return 0;
}
int roots_flight(sunrealtype, N_Vector y, sunrealtype* g, void* user) {
  const Model& m = model_of(user);
  const double* v = N_VGetArrayPointer(y);
  const Vec2 p(v[0], v[1]);
  g[0] = p.squaredNorm() - m.rho * m.rho;                                   // touches the shell
  g[1] = m.chord_normal.dot(p) - (m.chord_offset - m.in.ball_radius_m);     // touches the charge surface
  return 0;
}

// A ball that goes a whole revolution without leaving the lifter centrifuges at or above the critical speed;
// below it, it is trapped (an undercut face, high friction) and carried round.
TrajectoryOutcome not_released(double phi) {
  return phi >= 1 ? TrajectoryOutcome::centrifuging : TrajectoryOutcome::carried_over;
}

bool on_charge_arc(const ChargeSurface& c, double angle_rad) {
  const double from_toe = wrap_0_2pi(angle_rad - c.toe_angle_rad);
  return from_toe <= wrap_0_2pi(c.shoulder_angle_rad - c.toe_angle_rad);
}

void set_release_nan(TrajectoryResult& r) {
  r.release_angle_rad = r.release_angle_from_vertical_rad = nan;
  r.release_position_m = r.release_velocity_m_s = Vec2::Constant(nan);
  r.release_speed_m_s = nan;
}
void set_flight_nan(TrajectoryResult& r) {
  r.flight_time_s = r.impact_angle_rad = r.impact_speed_m_s = r.impact_distance_from_toe_m = r.fall_height_m = nan;
  r.impact_position_m = r.impact_velocity_m_s = Vec2::Constant(nan);
}

void fly(Model& m, SUNContext ctx, double max_step, TrajectoryResult& r) {
  const TrajectoryInput& in = m.in;
  const std::array<double, 4> y0 = {r.release_position_m.x(), r.release_position_m.y(), r.release_velocity_m_s.x(),
                                    r.release_velocity_m_s.y()};
  // Any flight inside the circle lasts less than the time to fall its diameter from rest plus a rise at the
  // release speed; ten times that is a safe bound that only a bug could reach.
  const double t_max = 10 * (std::sqrt(4 * in.mill_radius_m / in.gravity_m_s2) + r.release_speed_m_s / in.gravity_m_s2);
  Cvode cv(ctx, 4, rhs_flight, &m, 0.0, y0.data(), in.relative_tolerance, in.absolute_tolerance);
  std::array<int, 2> dirs = {+1, +1};
  cv.set_roots(2, roots_flight, dirs.data());
  cv.set_stop_time(t_max);
  cv.set_max_step(max_step);
  if (!cv.advance(t_max)) throw core::RunError("trajectory: the ball never met the shell or the charge within " + fmt_double(t_max) + " s of flight");
  r.cvode_steps += cv.steps();
  r.flight_time_s = cv.t();
  r.impact_position_m = {cv.y(0), cv.y(1)};
  r.impact_velocity_m_s = {cv.y(2), cv.y(3)};
  r.impact_speed_m_s = r.impact_velocity_m_s.norm();
  r.impact_angle_rad = wrap_0_2pi(std::atan2(cv.y(1), cv.y(0)));
  r.fall_height_m = r.release_position_m.y() - r.impact_position_m.y();
  const ChargeSurface& c = in.charge;
  const Vec2 toe = in.mill_radius_m * Vec2(std::cos(c.toe_angle_rad), std::sin(c.toe_angle_rad));
  const Vec2 shoulder = in.mill_radius_m * Vec2(std::cos(c.shoulder_angle_rad), std::sin(c.shoulder_angle_rad));
  const bool on_chord = cv.root_found(1) && !cv.root_found(0);
  if (!on_chord && r.flight_time_s < 1e-2 * two_pi / m.omega) {
    // A hop back onto the shell within 1 % of a revolution is no throw: the ball was let go where it is
    // weightless in the mill frame (phi = 1 at the top) and stays on the shell.
    r.outcome = not_released(in.speed_fraction);
    set_release_nan(r);
    set_flight_nan(r);
    return;
  }
  if (on_chord || on_charge_arc(c, r.impact_angle_rad)) {
    r.outcome = TrajectoryOutcome::lands_on_charge;
    r.impact_distance_from_toe_m = (r.impact_position_m - toe).dot((shoulder - toe).normalized());
  } else {
    r.outcome = TrajectoryOutcome::strikes_bare_liner;
    r.impact_distance_from_toe_m = nan;
  }
  if (in.flight_samples > 0) {
    // Second pass without roots, stopping at evenly spaced times (CV_NORMAL interpolates, so each sample has
    // the integrator's accuracy, not the step's).
    Cvode sampler(ctx, 4, rhs_flight, &m, 0.0, y0.data(), in.relative_tolerance, in.absolute_tolerance);
    sampler.set_stop_time(r.flight_time_s);
    const int n = std::max(in.flight_samples, 2);
    r.flight.push_back({0.0, r.release_position_m, r.release_velocity_m_s});
    for (int k = 1; k < n; ++k) {
      const double t = r.flight_time_s * k / (n - 1);
      sampler.advance(t);
      r.flight.push_back({sampler.t(), {sampler.y(0), sampler.y(1)}, {sampler.y(2), sampler.y(3)}});
    }
  }
}

}  // namespace

std::string_view outcome_name(TrajectoryOutcome outcome) {
  switch (outcome) {
    case TrajectoryOutcome::lands_on_charge: return "lands_on_charge";
    case TrajectoryOutcome::strikes_bare_liner: return "strikes_bare_liner";
    case TrajectoryOutcome::released_in_charge: return "released_in_charge";
    case TrajectoryOutcome::rolls_back: return "rolls_back";
    case TrajectoryOutcome::centrifuging: return "centrifuging";
    case TrajectoryOutcome::carried_over: return "carried_over";
  }
  return "unknown";
}

ChargeSurface ChargeSurface::from_fill(double fill_fraction, double incline_rad) {
  const double half = 0.5 * charge_angle_rad(fill_fraction);  // throws outside (0, 1)
  const double mid = 1.5 * core::pi + incline_rad;             // tilted towards the rising side
  ChargeSurface c;
  c.toe_angle_rad = mid - half;
  c.shoulder_angle_rad = mid + half - two_pi;
  return c;
}

std::vector<std::string> ChargeSurface::problems() const {
  // Any straight surface with the charge below it is a valid charge: the wetted arc runs counter-clockwise from
  // the toe to the shoulder, and the surface's incline, the arc's mid-angle minus 270 deg, is less than 90 deg
  // either way. The toe need not be on the descending side: a small charge inclined by more than its
  // half-angle lies wholly on the rising side, its toe past the bottom (35 deg takes every fill under 4.5 %
  // there, e.g. the 1.7 % bulk fill of configs/li2018_slice.toml).
  std::vector<std::string> p;
  const double arc = wrap_0_2pi(shoulder_angle_rad - toe_angle_rad);
  const double incline = wrap_0_2pi(toe_angle_rad + 0.5 * arc) - 1.5 * core::pi;
  const std::string which = "charge surface from toe_angle_deg " + fmt_double(core::rad_to_deg(toe_angle_rad)) +
                            " to shoulder_angle_deg " + fmt_double(core::rad_to_deg(shoulder_angle_rad));
  if (!std::isfinite(toe_angle_rad) || !std::isfinite(shoulder_angle_rad))
    p.push_back(which + ": both angles must be finite");
  else if (!(arc > 0))
    p.push_back(which + ": the toe and the shoulder must differ (the charge's wetted arc runs counter-clockwise from the toe "
                        "to the shoulder)");
  else if (!(std::abs(incline) < 0.5 * core::pi))
    p.push_back(which + ": the charge must lie below its surface, whose incline (the mid-angle of the arc from toe to "
                        "shoulder, minus 270) must be in (-90, 90) deg (got " + fmt_double(core::rad_to_deg(incline)) + ")");
  return p;
}

std::vector<std::string> TrajectoryInput::problems() const {
  std::vector<std::string> p;
  auto bad = [&](const std::string& field, double got, const std::string& allowed) {
    p.push_back("trajectory " + field + " must be " + allowed + " (got " + fmt_double(got) + ")");
  };
  if (!(mill_radius_m > 0)) bad("mill_radius_m", mill_radius_m, "> 0");
  if (!(ball_radius_m > 0 && ball_radius_m < 0.25 * mill_radius_m)) bad("ball_radius_m", ball_radius_m, "in (0, mill_radius_m / 4)");
  if (!(lifter_height_m >= 0 && lifter_height_m < 0.5 * mill_radius_m)) bad("lifter_height_m", lifter_height_m, "in [0, mill_radius_m / 2)");
  if (!(std::abs(face_angle_rad) < core::deg_to_rad(60))) bad("face_angle_deg", core::rad_to_deg(face_angle_rad), "in (-60, 60)");
  if (!(speed_fraction > 0 && speed_fraction < 5)) bad("speed_fraction", speed_fraction, "in (0, 5)");
  if (!(friction >= 0 && friction < 10)) bad("friction", friction, "in [0, 10)");
  if (!(gravity_m_s2 > 0)) bad("gravity_m_s2", gravity_m_s2, "> 0");
  if (!(relative_tolerance > 0 && relative_tolerance < 1e-3)) bad("relative_tolerance", relative_tolerance, "in (0, 1e-3)");
  if (!(absolute_tolerance > 0)) bad("absolute_tolerance", absolute_tolerance, "> 0");
  if (flight_samples < 0) bad("flight_samples", flight_samples, ">= 0");
  for (auto& q : charge.problems()) p.push_back(q);
  return p;
}

TrajectoryResult simulate_trajectory(const TrajectoryInput& in) {
  if (auto p = in.problems(); !p.empty()) throw core::InputError(std::move(p));
  const double rho = in.mill_radius_m - in.ball_radius_m;
  const double omega = in.speed_fraction * std::sqrt(in.gravity_m_s2 / rho);
  const bool smooth = in.lifter_height_m == 0;
  Model m(in, omega, rho, LifterPath(in.mill_radius_m, in.ball_radius_m, std::max(in.lifter_height_m, 1e-9), in.face_angle_rad),
          smooth);
  {
    const ChargeSurface& c = in.charge;
    const double half = 0.5 * wrap_0_2pi(c.shoulder_angle_rad - c.toe_angle_rad);
    const double mid = c.toe_angle_rad + half;
    m.chord_normal = {std::cos(mid), std::sin(mid)};
    m.chord_offset = in.mill_radius_m * std::cos(half);
  }
  SunContext sun;
  TrajectoryResult r;
  set_release_nan(r);
  set_flight_nan(r);
  r.shell_departure_angle_rad = nan;

  const Vec2 corner = smooth ? Vec2(rho, 0) : m.path.at(0).p;
  // Start with the ball at the bottom of the mill, at rest on the lifter; give up after one revolution.
  double t = 0, theta = -core::pi / 2 - std::atan2(corner.y(), corner.x());
  const double t_limit = two_pi / omega;
  // CVODE sees a root only as a sign change between step ends, and on these smooth, nearly polynomial
  // solutions its steps would grow to a large part of a revolution, long enough for a root function to dip
  // below zero and back unseen. 1/720 of a revolution (0.5 deg of mill rotation) bounds that window.
  const double max_step = t_limit / 720;
  bool stuck = true;
  double s = 0, sdot = 0;
  Vec2 release_p_mill, release_w_mill;
  for (int phase = 0;; ++phase) {
    if (phase > 1000) throw core::RunError("trajectory: more than 1000 stick/slide switches; the inputs make the ball chatter");
    if (stuck && !smooth) {
      // A root function already past zero when the ball comes to rest would never cross again: act now.
      m.s = s;
      std::array<double, 4> g{};
      stuck_conditions(m, theta, g.data());
      if (g[2] < 0) {
        release_p_mill = m.path.at(s).p;
        release_w_mill = Vec2::Zero();
        break;
      }
      if (g[0] > 0 || g[1] > 0) {
        stuck = false;
        sdot = 0;
        m.direction = g[0] > 0 ? +1 : -1;
      }
    }
    if (stuck) {
      m.s = s;
      Cvode cv(sun.ctx, 1, rhs_stuck, &m, t, &theta, in.relative_tolerance, in.absolute_tolerance);
      std::array<int, 3> dirs = smooth ? std::array<int, 3>{-1, 0, 0} : std::array<int, 3>{+1, +1, -1};
      cv.set_roots(smooth ? 1 : 3, roots_stuck, dirs.data());
      cv.set_stop_time(t_limit);
      cv.set_max_step(max_step);
      const bool root = cv.advance(t_limit);
      r.cvode_steps += cv.steps();
      t = cv.t();
      theta = cv.y(0);
      const Vec2 p = smooth ? corner : m.path.at(s).p;
      if (!root) {
        r.outcome = not_released(in.speed_fraction);
        r.carry_time_s = t;
        return r;
      }
      if (smooth || cv.root_found(2)) {  // the normal force vanished with the ball at rest
        if (std::isnan(r.shell_departure_angle_rad)) r.shell_departure_angle_rad = m.lab_angle(theta, p);
        release_p_mill = p;
        release_w_mill = Vec2::Zero();
        break;
      }
      if (s == 0 && std::isnan(r.shell_departure_angle_rad)) r.shell_departure_angle_rad = m.lab_angle(theta, p);
      stuck = false;
      sdot = 0;
      m.direction = cv.root_found(0) ? +1 : -1;
      continue;
    }
    // Sliding along the current segment of the path (face or tip arc).
    const double face = m.path.face_length_m();
    const bool on_face = s < face || (s == face && m.direction < 0 && face > 0);
    m.seg_lo = on_face ? 0.0 : face;
    m.seg_hi = on_face ? face : m.path.end_m();
    if (sliding_normal(m, theta, s, sdot, nullptr, nullptr) < 0) {  // e.g. entering the tip arc too fast
      const PathPoint q = m.path.at(s);
      release_p_mill = q.p;
      release_w_mill = sdot * q.tangent;
      break;
    }
    std::array<double, 3> y0 = {theta, s, sdot};
    Cvode cv(sun.ctx, 3, rhs_sliding, &m, t, y0.data(), in.relative_tolerance, in.absolute_tolerance);
    std::array<int, 4> dirs = {-1, m.direction > 0 ? -1 : +1, +1, -1};
    cv.set_roots(4, roots_sliding, dirs.data());
    cv.set_stop_time(t_limit);
    cv.set_max_step(max_step);
    const bool root = cv.advance(t_limit);
    r.cvode_steps += cv.steps();
    t = cv.t();
    theta = cv.y(0);
    s = cv.y(1);
    sdot = cv.y(2);
    if (!root) {
      r.outcome = not_released(in.speed_fraction);
      r.carry_time_s = t;
      return r;
    }
    if (cv.root_found(0)) {
      const PathPoint q = m.path.at(s);
      release_p_mill = q.p;
      release_w_mill = sdot * q.tangent;
      break;
    }
    if (cv.root_found(2)) {
      s = m.seg_hi;
      if (s >= m.path.end_m()) {
        r.outcome = TrajectoryOutcome::rolls_back;
        r.carry_time_s = t;
        r.slide_distance_m = s;
        return r;
      }
      continue;  // onto the tip arc
    }
    if (cv.root_found(3)) {
      s = m.seg_lo;
      if (s <= 0) {  // back in the corner: the shell stops the ball (inelastic)
        s = 0;
        sdot = 0;
        stuck = true;
      }
      continue;
    }
    // Came to rest on the lifter.
    sdot = 0;
    stuck = true;
  }

  r.carry_time_s = t;
  r.slide_distance_m = s;
  r.release_position_m = rotate(release_p_mill, theta);
  r.release_velocity_m_s = rotate(release_w_mill + omega * z_cross(release_p_mill), theta);
  r.release_speed_m_s = r.release_velocity_m_s.norm();
  r.release_angle_rad = std::atan2(r.release_position_m.y(), r.release_position_m.x());
  r.release_angle_from_vertical_rad = core::pi / 2 - r.release_angle_rad;
  if (m.chord_normal.dot(r.release_position_m) > m.chord_offset - in.ball_radius_m) {
    r.outcome = TrajectoryOutcome::released_in_charge;
    return r;
  }
  fly(m, sun.ctx, max_step, r);
  return r;
}

std::vector<TrajectoryTableRow> trajectory_table(double mill_radius_m, double ball_radius_m, double lifter_height_m,
                                                 const std::vector<double>& face_angles_rad,
                                                 const std::vector<double>& speed_fractions, double friction,
                                                 const ChargeSurface& charge) {
  std::vector<TrajectoryTableRow> rows;
  for (double alpha : face_angles_rad)
    for (double phi : speed_fractions) {
      TrajectoryInput in;
      in.mill_radius_m = mill_radius_m;
      in.ball_radius_m = ball_radius_m;
      in.lifter_height_m = lifter_height_m;
      in.face_angle_rad = alpha;
      in.speed_fraction = phi;
      in.friction = friction;
      in.charge = charge;
      in.flight_samples = 0;
      rows.push_back({alpha, phi, simulate_trajectory(in)});
    }
  return rows;
}

}  // namespace liftopt::objectives
