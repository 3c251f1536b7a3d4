#include "objectives/mill_objectives.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "core/text.hpp"
#include "core/units.hpp"
#include "geometry/properties.hpp"
#include "objectives/charge_profile.hpp"

namespace liftopt::objectives {
namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();

/// Batch index of a time since the window start: a whole revolution of the window, or in an adaptive run one of
/// its RunRecord::batches_per_revolution parts (a lifter pitch).
struct Batches {
  double period_s;
  int count;
  int per_revolution = 1;
  int of(double t) const { return std::clamp(static_cast<int>(std::floor(t / period_s)), 0, count - 1); }
};

Batches batches_of(const dem::RunRecord& run) {
  if (run.mill_speed_rad_s > 0) {
    const double period = 2 * core::pi / run.mill_speed_rad_s;
    const int n = std::max(1, static_cast<int>(std::lround(run.measured_time_s / period)));
    const int per = std::max(1, run.batches_per_revolution);
    return {run.measured_time_s / (n * per), n * per, per};
  }
  const int n = 4;
  return {std::max(run.measured_time_s, 1e-30) / n, n, 1};
}

/// The estimate of per-batch sums num/den (a ratio estimate per batch): each revolution's ratio of its sums and,
/// with finer batches, theirs (dem::window_estimate; with one batch a revolution, batch means of the ratios).
Estimate ratio_batches(const std::vector<double>& num, const std::vector<double>& den, int per_revolution = 1) {
  std::vector<double> v, rev;
  for (std::size_t i = 0; i < num.size(); ++i)
    if (den[i] > 0) v.push_back(num[i] / den[i]);
  if (v.empty()) return {nan, nan, 0};
  if (per_revolution <= 1) return dem::batch_means(v);
  for (std::size_t r = 0; r + per_revolution <= num.size(); r += per_revolution) {
    double n = 0, d = 0;
    for (int k = 0; k < per_revolution; ++k) n += num[r + k], d += den[r + k];
    if (d > 0) rev.push_back(n / d);
  }
  return dem::window_estimate(rev, v);
}

/// Batch means of values observed at instants (each batch: the mean of its observations; with finer batches than
/// revolutions, dem::window_estimate of the revolutions' and theirs).
class InstantAverager {
 public:
  explicit InstantAverager(int batches, int per_revolution = 1) : sum_(batches, 0.0), n_(batches, 0), per_(std::max(1, per_revolution)) {}
  void add(int batch, double value) {
    if (!std::isfinite(value)) return;
    sum_[batch] += value;
    n_[batch] += 1;
  }
  Estimate estimate() const {
    std::vector<double> v, rev;
    for (std::size_t i = 0; i < sum_.size(); ++i)
      if (n_[i] > 0) v.push_back(sum_[i] / n_[i]);
    if (v.empty()) return {nan, nan, 0};
    if (per_ == 1) return dem::batch_means(v);
    for (std::size_t r = 0; r + per_ <= sum_.size(); r += per_) {
      double s = 0;
      int n = 0;
      for (int k = 0; k < per_; ++k) s += sum_[r + k], n += n_[r + k];
      if (n > 0) rev.push_back(s / n);
    }
    return dem::window_estimate(rev, v);
  }

 private:
  std::vector<double> sum_;
  std::vector<int> n_;
  int per_ = 1;
};

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return nan;
  std::sort(v.begin(), v.end());
  const double x = p / 100.0 * (v.size() - 1);
  const auto i = static_cast<std::size_t>(std::floor(x));
  const double f = x - i;
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

/// Position angle of a point (core/frame.hpp): counter-clockwise (the turning direction) from the 3 o'clock
/// position +x, in (-180, 180] deg, so the charge's centre of mass (bottom -90, lifted towards 0) never crosses
/// the cut. Reported angles are wrapped to [0, 360), the convention of the trajectory model too.
double position_angle_deg(double x, double y) { return core::rad_to_deg(std::atan2(y, x)); }
double wrap_360(double deg) { return deg < 0 ? deg + 360 : deg; }

ForceStats force_stats(const dem::ForceSamples& f) {
  ForceStats s;
  s.samples = f.normal_N.size();
  if (f.normal_N.empty()) return s;
  s.mean_normal_N = f.mean_normal_N();
  s.p95_normal_N = f.percentile_normal_N(95);
  s.p99_normal_N = f.percentile_normal_N(99);
  s.mean_tangential_N = f.mean_tangential_N();
  s.p95_tangential_N = f.percentile_tangential_N(95);
  s.p99_tangential_N = f.percentile_tangential_N(99);
  s.tangential_over_normal = s.mean_normal_N > 0 ? s.mean_tangential_N / s.mean_normal_N : nan;
  return s;
}

/// The standard error of a material pair's collisions per second (a <= b) over the window's whole revolutions,
/// from the per-revolution histograms (RunRecord::collision_energy_by_batch: by the revolution in which a
/// collision ends, as the window's rate counts them). Their joint split holds a wall contact as (particle's
/// material, wall's) unsorted, so both orders are summed for a wall. NaN under two whole revolutions.
double pair_rate_stderr(const dem::RunRecord& run, int a, int b) {
  if (!(run.mill_speed_rad_s > 0) || !(run.measured_time_s > 0)) return nan;
  const double period = 2 * core::pi / run.mill_speed_rad_s;
  // a window of 3 revolutions is a whole number of steps and may be 2.99999 of them
  const int whole = static_cast<int>(std::floor(run.measured_time_s / period + 1e-3));
  if (whole < 2 || static_cast<int>(run.collision_energy_by_batch.size()) < whole) return nan;
  std::vector<double> rate;
  for (int r = 0; r < whole; ++r) {
    const dem::EnergyHistogram& h = run.collision_energy_by_batch[static_cast<std::size_t>(r)];
    const int nm = h.material_count;
    if (a >= nm || b >= nm) return nan;
    std::uint64_t n = 0;
    const auto add = [&](const std::vector<std::vector<std::uint64_t>>& by_pair, int i, int j) {
      for (std::uint64_t x : by_pair[static_cast<std::size_t>(i * nm + j)]) n += x;
    };
    for (int kind = 0; kind < dem::pair_kind_count; ++kind) {
      const auto& by_pair = h.counts_by_kind_and_material_pair[static_cast<std::size_t>(kind)];
      if (by_pair.size() < static_cast<std::size_t>(nm * nm)) continue;
      add(by_pair, a, b);
      if (kind != static_cast<int>(dem::PairKind::ball_ball) && a != b) add(by_pair, b, a);
    }
    rate.push_back(static_cast<double>(n) / period);
  }
  return dem::batch_means(rate).stderr_;
}

}  // namespace

std::string_view regime_name(Regime r) {
  switch (r) {
    case Regime::slipping: return "slipping";
    case Regime::slumping: return "slumping";
    case Regime::rolling: return "rolling";
    case Regime::cascading: return "cascading";
    case Regime::cataracting: return "cataracting";
    case Regime::centrifuging: return "centrifuging";
  }
  return "?";
}

MillObjectives compute_objectives(const dem::RunRecord& run, const dem::Scene& scene, const ObjectiveSettings& settings) {
  MillObjectives o;
  o.net_power_W = run.net_power_W;
  o.net_power_work_W = run.net_power_work_W;
  o.kinetic_energy_J = run.kinetic_energy_J;
  const Batches B = batches_of(run);
  const double omega = run.mill_speed_rad_s;
  const bool has_mill = scene.mill.has_value();
  const double R = has_mill ? scene.mill->geometry.radius_m() : nan;

  // Milling rate (seed 001 eq 9): dissipation in contacts over the contacts begun, per revolution.
  {
    std::vector<double> energy(B.count, 0.0), contacts(B.count, 0.0);
    double previous_t = 0;
    std::uint64_t begun = 0;
    for (const dem::Sample& s : run.samples) {
      const int b = B.of(0.5 * (previous_t + s.time_s));
      energy[b] += s.dissipation_W * (s.time_s - previous_t);
      contacts[b] += s.collisions_begun;
      begun += s.collisions_begun;
      previous_t = s.time_s;
    }
    o.milling_rate_J_per_contact = ratio_batches(energy, contacts, B.per_revolution);
    o.contacts_per_s = run.measured_time_s > 0 ? begun / run.measured_time_s : 0;
    // its spread from the same per-batch counts over each batch's seconds (the mean stays the window's count / time)
    o.contacts_per_s_stderr = ratio_batches(contacts, std::vector<double>(B.count, B.period_s), B.per_revolution).stderr_;
  }

  // Impact energy rate: collisions that dissipated more than the threshold, per second. The log is capped
  // (Settings::max_collision_records); when it is full it holds the collisions that ended first, so the rate is
  // taken over the part of the window the log covers (up to the last logged collision's start), each batch over
  // its covered seconds, rather than the log's energy over the whole window.
  const double logged_until_s = [&] {
    if (!run.collisions_truncated) return run.measured_time_s;
    double t = 0;
    for (const dem::Collision& c : run.collisions) t = std::max(t, static_cast<double>(c.begin_s));
    return t;
  }();
  std::vector<double> covered_s(B.count, 0.0);
  for (int b = 0; b < B.count; ++b)
    covered_s[b] = run.collisions_truncated ? std::clamp(logged_until_s - b * B.period_s, 0.0, B.period_s) : B.period_s;
  const auto logged = [&](const dem::Collision& c) { return !run.collisions_truncated || c.begin_s < logged_until_s; };
  {
    std::vector<double> energy(B.count, 0.0);
    for (const dem::Collision& c : run.collisions)
      if (logged(c) && c.dissipated_J > settings.impact_energy_threshold_J) energy[B.of(c.begin_s)] += c.dissipated_J;
    o.impact_energy_rate_W = ratio_batches(energy, covered_s, B.per_revolution);
  }

  // Collision-energy spectrum, all pair kinds, per second of window.
  {
    const dem::EnergyHistogram& h = run.collision_energy;
    std::size_t bins = 0;
    for (const auto& c : h.counts) bins = std::max(bins, c.size());
    for (std::size_t k = 0; k < bins; ++k) {
      double n = 0;
      for (const auto& c : h.counts) n += k < c.size() ? static_cast<double>(c[k]) : 0.0;
      o.collision_spectrum.push_back({h.bin_lower_J(static_cast<int>(k)), h.bin_lower_J(static_cast<int>(k) + 1),
                                      run.measured_time_s > 0 ? n / run.measured_time_s : 0});
    }
  }

  // The same records by material pair: the spectrum from the complete histogram, the milling rate and impact energy
  // from the collision log (as impact_energy_rate_W).
  {
    const dem::EnergyHistogram& h = run.collision_energy;
    const int nm = h.material_count;
    for (int a = 0; a < nm; ++a)
      for (int b = a; b < nm; ++b) {
        const auto& counts = h.counts_by_material_pair[static_cast<std::size_t>(a * nm + b)];
        std::uint64_t n = 0;
        for (auto x : counts) n += x;
        if (n == 0) continue;
        MaterialPairCollisions m;
        const auto name = [&](int k) { return k < static_cast<int>(scene.materials.size()) ? scene.materials[k].name : std::to_string(k); };
        m.pair = name(a) + "/" + name(b);
        const double per_s = run.measured_time_s > 0 ? 1 / run.measured_time_s : 0;
        m.collisions_per_s = static_cast<double>(n) * per_s;
        m.collisions_per_s_stderr = pair_rate_stderr(run, a, b);
        for (std::size_t k = 0; k < o.collision_spectrum.size(); ++k)
          m.spectrum.push_back({o.collision_spectrum[k].lower_J, o.collision_spectrum[k].upper_J,
                                k < counts.size() ? static_cast<double>(counts[k]) * per_s : 0});
        std::vector<double> energy(B.count, 0.0), count(B.count, 0.0), impact(B.count, 0.0);
        for (const dem::Collision& c : run.collisions)
          if (c.material_a == a && c.material_b == b && logged(c)) {
            const int batch = B.of(c.begin_s);
            energy[batch] += c.dissipated_J;
            count[batch] += 1;
            if (c.dissipated_J > settings.impact_energy_threshold_J) impact[batch] += c.dissipated_J;
          }
        m.milling_rate_J_per_contact = ratio_batches(energy, count, B.per_revolution);
        m.impact_energy_rate_W = ratio_batches(impact, covered_s, B.per_revolution);
        o.collisions_by_material_pair.push_back(std::move(m));
      }
  }

  // Charge angle from the centre of mass at every sample.
  InstantAverager charge_angle(B.count, B.per_revolution);
  std::vector<double> charge_angles;
  for (const dem::Sample& s : run.samples) {
    const double a = position_angle_deg(s.x_cm_m, s.y_cm_m);
    charge_angle.add(B.of(s.time_s), a);
    charge_angles.push_back(a);
  }
  o.charge_angle_deg = charge_angle.estimate();
  o.charge_angle_deg.mean = wrap_360(o.charge_angle_deg.mean);

  // Snapshot analyses: free flight, rigid rotation with the shell, shoulder and toe, lift height.
  InstantAverager airborne(B.count, B.per_revolution), rigid(B.count, B.per_revolution), rigid_upper(B.count, B.per_revolution),
      lift(B.count, B.per_revolution);
  o.shoulder_angle_deg = o.toe_angle_deg = {nan, nan, 0};
  if (!run.snapshots.empty() && has_mill) {
    const std::size_t n = run.snapshots.front().particles.size();
    std::vector<double> mass(n);
    double total_mass = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const auto& p = run.snapshots.front().particles[i];
      const double rho = scene.materials.at(static_cast<std::size_t>(p.material)).density_kg_m3;
      mass[i] = rho * 4.0 / 3.0 * core::pi * std::pow(static_cast<double>(p.radius_m), 3);
      total_mass += mass[i];
    }
    // Free flight: the contact-free interval that contains the snapshot instant must last at least sqrt(2 k d / g),
    // the time to fall k = free_flight_diameters diameters. The interval starts at t - time_since_contact; its
    // length is bounded below by the last snapshot that still sees the same interval (the snapshot spacing sets
    // the resolution).
    const double g = scene.gravity_m_s2.norm();
    const std::size_t m = run.snapshots.size();
    std::vector<std::vector<char>> in_flight(m, std::vector<char>(n, 0));
    for (std::size_t i = 0; i < n; ++i) {
      const double d = 2.0 * run.snapshots.front().particles[i].radius_m;
      const double t_free = std::sqrt(2 * settings.free_flight_diameters * d / g);
      std::size_t k = 0;
      while (k < m) {
        const auto& p = run.snapshots[k].particles[i];
        if (p.in_contact) { ++k; continue; }
        const double start = run.snapshots[k].time_s - p.time_since_contact_s;
        std::size_t last = k;
        const double tol = 1e-3 + 1e-4 * std::abs(start);
        while (last + 1 < m) {
          const auto& q = run.snapshots[last + 1].particles[i];
          if (q.in_contact || std::abs(run.snapshots[last + 1].time_s - q.time_since_contact_s - start) > tol) break;
          ++last;
        }
        if (run.snapshots[last].time_s - start >= t_free)
          for (std::size_t j = k; j <= last; ++j) in_flight[j][i] = 1;
        k = last + 1;
      }
    }
    // The tallest row's tips bound the pockets (a hi-lo liner: the high bars).
    double h_lifter = 0;
    for (const geometry::LifterLayout& row : scene.mill->geometry.lifter_rows)
      if (row.count > 0) h_lifter = std::max(h_lifter, geometry::profile_height_m(row.profile));
    for (std::size_t k = 0; k < m; ++k) {
      const dem::Snapshot& s = run.snapshots[k];
      const int b = B.of(s.time_s);
      double air = 0, rig = 0, rig_up = 0;
      std::vector<double> heights;
      for (std::size_t i = 0; i < n; ++i) {
        const auto& p = s.particles[i];
        const double x = p.x_m, y = p.y_m;
        if (in_flight[k][i]) air += mass[i];
        // Turning with the shell: velocity within 10 % of the shell speed of the velocity omega ez x r.
        const double dvx = p.vx_m_s - (-omega * y), dvy = p.vy_m_s - (omega * x);
        const bool with_shell = omega > 0 && std::hypot(dvx, dvy) < 0.1 * omega * R;
        if (with_shell) {
          rig += mass[i];
          if (y > 0) rig_up += mass[i];
        }
        heights.push_back(y + R);
      }
      airborne.add(b, air / total_mass);
      rigid.add(b, rig / total_mass);
      rigid_upper.add(b, rig_up / total_mass);
      if (h_lifter > 0) lift.add(b, percentile(heights, 99) / h_lifter);
    }
    // Toe and shoulder of the bed (objectives/charge_profile.hpp): the solid fraction in a layer from the lifter
    // tips inwards, two volume-weighted mean ball diameters thick, balls in free flight left out.
    double volume = 0, volume_diameter = 0;
    for (const auto& p : run.snapshots.front().particles) {
      const double v = std::pow(static_cast<double>(p.radius_m), 3);
      volume += v;
      volume_diameter += v * 2.0 * p.radius_m;
    }
    ShellLayer layer;
    layer.outer_radius_m = R - h_lifter;
    layer.thickness_m = settings.bed_layer_diameters * (volume > 0 ? volume_diameter / volume : 0.0);
    layer.length_m = scene.mill->geometry.length_m;
    layer.bin_deg = settings.bed_bin_deg;
    layer.threshold_fraction = settings.bed_threshold_fraction;
    std::vector<int> batch(m);
    for (std::size_t k = 0; k < m; ++k) batch[k] = B.of(run.snapshots[k].time_s);
    const BedEnds bed = bed_ends(run.snapshots, batch, B.count, in_flight, layer);
    o.toe_angle_deg = bed.toe_angle_deg;
    o.shoulder_angle_deg = bed.shoulder_angle_deg;
  }
  o.cataracting_fraction = airborne.estimate();
  o.rigid_fraction = rigid.estimate();
  o.relative_lifting_height = lift.estimate();

  // Regime from the measured charge (not from the speed alone).
  {
    const double air = o.cataracting_fraction.mean, rig = o.rigid_fraction.mean;
    const double rig_up = rigid_upper.estimate().mean;
    double angle_sd = 0;
    if (charge_angles.size() > 1) {
      double mean = 0;  // of the unwrapped angles, in (-180, 180]
      for (double a : charge_angles) mean += a / charge_angles.size();
      for (double a : charge_angles) angle_sd += (a - mean) * (a - mean);
      angle_sd = std::sqrt(angle_sd / (charge_angles.size() - 1));
    }
    const auto g3 = [](double x) { return core::format_general(x, 3); };
    std::ostringstream why;
    why << "mass fractions airborne " << g3(air) << ", turning with shell " << g3(rig) << " (above axis " << g3(rig_up)
        << "); charge angle " << g3(o.charge_angle_deg.mean) << " deg (sd " << g3(angle_sd) << " deg)";
    if (std::isfinite(rig) && (rig_up >= 0.2 || rig >= 0.8)) o.regime = Regime::centrifuging;
    else if (std::isfinite(air) && air >= settings.cataracting_threshold) o.regime = Regime::cataracting;
    else if (std::abs(o.charge_angle_deg.mean - 270) < 5) o.regime = Regime::slipping;  // not lifted off the bottom
    else if (angle_sd > 3 && air < 0.002) o.regime = Regime::slumping;
    else if (air >= 0.002) o.regime = Regime::cascading;
    else o.regime = Regime::rolling;
    o.regime_reason = why.str();
  }

  o.forces_ball_ball = force_stats(run.forces_ball_ball);
  o.forces_ball_wall = force_stats(run.forces_ball_wall);

  if (has_mill && scene.mill->geometry.lifter_count() > 0) {
    // Each lifter's wetted face area is its row's (lifters are numbered row by row).
    const geometry::MillProperties props = geometry::mill_properties(scene.mill->geometry);
    std::vector<double> face_area_m2;
    for (const geometry::LifterRowProperties& row : props.rows)
      face_area_m2.insert(face_area_m2.end(), row.count, row.exposed_perimeter_m * scene.mill->geometry.length_m);
    for (std::size_t i = 0; i < run.lifter_loads.size(); ++i) {
      const dem::LifterLoad& l = run.lifter_loads[i];
      const double a = i < face_area_m2.size() ? face_area_m2[i] : 0;
      LifterWear w;
      w.mean_force_N = l.mean_force_N, w.peak_force_N = l.peak_force_N, w.mean_force_by_revolution_N = l.mean_force_by_revolution_N;
      w.impact_power_W = l.impact_power_W, w.impact_power_per_face_area_W_m2 = a > 0 ? l.impact_power_W / a : nan;
      o.lifters.push_back(std::move(w));
    }
  }
  return o;
}

}  // namespace liftopt::objectives
