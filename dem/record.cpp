#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include "dem/estimate.hpp"
#include "dem/interaction.hpp"
#include "dem/model.hpp"
#include "dem/run_record.hpp"
#include "dem/scene.hpp"
#include "dem/settings.hpp"
#include "core/units.hpp"

namespace liftopt::dem {

Estimate batch_means(std::span<const double> v) {
  Estimate e;
  e.batches = static_cast<int>(v.size());
  if (v.empty()) return {NAN, NAN, 0};
  e.mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  if (v.size() >= 2) {
    double ss = 0;
    for (double x : v) ss += (x - e.mean) * (x - e.mean);
    e.stderr_ = std::sqrt(ss / static_cast<double>(v.size() - 1) / static_cast<double>(v.size()));
  }
  return e;
}

Estimate window_estimate(std::span<const double> rev, std::span<const double> sub) {
  Estimate e = batch_means(rev);
  if (sub.size() < 2 || sub.size() <= rev.size()) return e;
  const Estimate s = batch_means(sub);
  double num = 0, den = 0;
  for (std::size_t i = 0; i < sub.size(); ++i) {
    den += (sub[i] - s.mean) * (sub[i] - s.mean);
    if (i + 1 < sub.size()) num += (sub[i] - s.mean) * (sub[i + 1] - s.mean);
  }
  const double r = std::clamp(den > 0 ? num / den : 0.0, 0.0, 0.9);
  const double sub_se = s.stderr_ * std::sqrt((1 + r) / (1 - r));
  if (!(e.stderr_ >= sub_se)) {  // a NaN revolutions' error (under two revolutions) takes the finer one
    e.stderr_ = sub_se;
    e.batches = s.batches;
  }
  return e;
}

double student_t_one_sigma(int dof) {
  // t(0.841345, dof) by numerical integration of the t density; above 30 the Cornish-Fisher expansion
  // z + (z^3 + z) / (4 dof) + (5 z^5 + 16 z^3 + 3 z) / (96 dof^2) at z = 1, within 1e-4 there
  static constexpr double table[30] = {1.8373, 1.3213, 1.1969, 1.1416, 1.1105, 1.0906, 1.0767, 1.0665, 1.0587, 1.0526,
                                       1.0476, 1.0434, 1.0400, 1.0370, 1.0345, 1.0322, 1.0303, 1.0286, 1.0270, 1.0256,
                                       1.0244, 1.0232, 1.0222, 1.0213, 1.0204, 1.0196, 1.0189, 1.0182, 1.0175, 1.0169};
  if (dof < 1) return INFINITY;
  if (dof <= 30) return table[dof - 1];
  const double v = dof;
  return 1 + 0.5 / v + 0.25 / (v * v);
}

double rayleigh_time_s(const Material& m, double radius_m) {
  // seed 003 eq 6
  return core::pi * radius_m * std::sqrt(m.density_kg_m3 / shear_modulus_Pa(m)) / (0.1631 * m.poisson_ratio + 0.8766);
}

std::string_view stop_reason_name(StopReason r) {
  switch (r) {
    case StopReason::fixed_length: return "fixed length";
    case StopReason::precision_reached: return "precision reached";
    case StopReason::maximum_reached: return "maximum revolutions reached";
  }
  return "?";
}

double EnergyHistogram::bin_lower_J(int k) const { return lo_J * std::pow(10.0, static_cast<double>(k) / bins_per_decade); }

void EnergyHistogram::size_joint_split(int materials) {
  material_count = materials;
  for (auto& by_pair : counts_by_kind_and_material_pair) by_pair.assign(static_cast<std::size_t>(materials > 0 ? materials * materials : 0), {});
}

namespace {
double mean_of(const std::vector<float>& v) {
  if (v.empty()) return NAN;
  double s = 0;
  for (float x : v) s += x;
  return s / static_cast<double>(v.size());
}
double percentile_of(std::vector<float> v, double p) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  // linear interpolation between order statistics
  const double pos = std::clamp(p, 0.0, 100.0) / 100.0 * static_cast<double>(v.size() - 1);
  const auto k = static_cast<std::size_t>(pos);
  const double f = pos - static_cast<double>(k);
  return k + 1 < v.size() ? v[k] * (1 - f) + v[k + 1] * f : v[k];
}
}  // namespace

double ForceSamples::mean_normal_N() const { return mean_of(normal_N); }
double ForceSamples::mean_tangential_N() const { return mean_of(tangential_N); }
double ForceSamples::percentile_normal_N(double p) const { return percentile_of(normal_N, p); }
double ForceSamples::percentile_tangential_N(double p) const { return percentile_of(tangential_N, p); }

std::vector<std::string> Scene::problems() const {
  std::vector<std::string> p;
  const int nm = static_cast<int>(materials.size());
  if (nm == 0) p.push_back("scene has no materials");
  for (int k = 0; k < nm; ++k) {
    const Material& m = materials[k];
    const std::string at = "materials[" + std::to_string(k) + "] '" + m.name + "': ";
    if (!(m.density_kg_m3 > 0)) p.push_back(at + "density_kg_m3 must be > 0 (got " + std::to_string(m.density_kg_m3) + ")");
    if (!(m.restitution > 0 && m.restitution <= 1))
      p.push_back(at + "restitution must be in (0, 1] (got " + std::to_string(m.restitution) + ")");
    if (!(m.friction >= 0)) p.push_back(at + "friction must be >= 0");
    if (!(m.rolling_friction >= 0)) p.push_back(at + "rolling_friction must be >= 0");
    if (std::holds_alternative<Linear>(contact)) {
      if (!(m.kn_N_m > 0 && m.ks_N_m > 0)) p.push_back(at + "kn_N_m and ks_N_m must be > 0 for the linear model");
    } else {
      if (!(m.youngs_modulus_Pa > 0)) p.push_back(at + "youngs_modulus_Pa must be > 0 for hertz_mindlin");
      if (!(m.poisson_ratio > -1 && m.poisson_ratio < 0.5)) p.push_back(at + "poisson_ratio must be in (-1, 0.5)");
    }
  }
  auto bad_mat = [&](int k) { return k < 0 || k >= nm; };
  for (std::size_t i = 0; i < particles.size(); ++i) {
    const Particle& q = particles[i];
    if (!(q.radius_m > 0)) p.push_back("particles[" + std::to_string(i) + "]: radius_m must be > 0");
    if (bad_mat(q.material)) p.push_back("particles[" + std::to_string(i) + "]: material index out of range");
    if (!q.position_m.allFinite() || !q.velocity_m_s.allFinite() || !q.angular_velocity_rad_s.allFinite())
      p.push_back("particles[" + std::to_string(i) + "]: non-finite state");
  }
  for (std::size_t i = 0; i < media.size(); ++i) {
    const MediaClass& c = media[i];
    const std::string at = "media[" + std::to_string(i) + "]: ";
    if (!(c.diameter_m > 0)) p.push_back(at + "diameter_m must be > 0");
    if (bad_mat(c.material)) p.push_back(at + "material index out of range");
    if (c.count < 0 || (c.count == 0 && !(c.fill_fraction > 0 && c.fill_fraction < 0.6)))
      p.push_back(at + "give count > 0 or fill_fraction in (0, 0.6)");
  }
  if (!media.empty() && !mill) p.push_back("media need a mill to be filled into");
  if (mill) {
    if (!(mill->geometry.diameter_m > 0 && mill->geometry.length_m > 0)) p.push_back("mill: diameter_m and length_m must be > 0");
    if (bad_mat(mill->shell_material) || bad_mat(mill->lifter_material) || bad_mat(mill->lid_material))
      p.push_back("mill: wall material index out of range");
    for (std::size_t r = 0; r < mill->row_lifter_materials.size(); ++r)
      if (bad_mat(mill->row_lifter_materials[r])) p.push_back("mill: row " + std::to_string(r) + " lifter material index out of range");
  }
  for (std::size_t i = 0; i < planes.size(); ++i) {
    if (bad_mat(planes[i].material)) p.push_back("planes[" + std::to_string(i) + "]: material index out of range");
    if (!(std::abs(planes[i].normal.norm() - 1) < 1e-9)) p.push_back("planes[" + std::to_string(i) + "]: normal must be a unit vector");
  }
  if (!(mill_speed_rad_s >= 0)) p.push_back("mill_speed_rad_s must be >= 0 (the mill turns counter-clockwise about +z)");
  if (periodic_length_m && !(*periodic_length_m > 0)) p.push_back("periodic_length_m must be > 0");
  if (!gravity_m_s2.allFinite()) p.push_back("gravity must be finite");
  for (std::string& s : interaction_problems(*this)) p.push_back(std::move(s));
  return p;
}

std::vector<std::string> Settings::problems() const {
  std::vector<std::string> p;
  if (!(timestep_s >= 0)) p.push_back("timestep_s must be >= 0 (0 = automatic)");
  if (!(timestep_fraction > 0 && timestep_fraction <= 1)) p.push_back("timestep_fraction must be in (0, 1]");
  if (!(skin_fraction > 0 && skin_fraction <= 2)) p.push_back("skin_fraction must be in (0, 2]");
  if (!(periodic_skin_fraction > 0 && periodic_skin_fraction <= 2)) p.push_back("periodic_skin_fraction must be in (0, 2]");
  if (!(near_skin_fraction > 0 && near_skin_fraction <= 1)) p.push_back("near_skin_fraction must be in (0, 1]");
  if (threads < 0) p.push_back("threads must be >= 0 (0 = automatic)");
  if (particles_per_block < 1) p.push_back("particles_per_block must be >= 1");
  if (!(spinup_revolutions >= 0) || !(measured_revolutions >= 0)) p.push_back("revolutions must be >= 0");
  if (samples_per_revolution < 1) p.push_back("samples_per_revolution must be >= 1");
  if (!(spinup_s >= 0) || !(measured_s >= 0) || !(sample_interval_s >= 0)) p.push_back("durations must be >= 0");
  if (batches < 1) p.push_back("batches must be >= 1");
  if (batches_per_revolution < 1) p.push_back("batches_per_revolution must be >= 1");
  if (!(spinup_change_tolerance > 0)) p.push_back("spinup_change_tolerance must be > 0");
  if (!(overlap_limit_fraction > 0 && overlap_limit_fraction < 1)) p.push_back("overlap_limit_fraction must be in (0, 1)");
  if (!(settle_max_s > 0) || !(settle_min_s >= 0)) p.push_back("settle times must be positive");
  if (final_revolution_frames < 0) p.push_back("final_revolution_frames must be >= 0");
  if (!(settle_kinetic_energy_per_particle_J >= 0) || !(settle_kinetic_energy_fraction >= 0) ||
      !(settle_kinetic_energy_per_particle_J > 0 || settle_kinetic_energy_fraction > 0))
    p.push_back("settle_kinetic_energy_per_particle_J and settle_kinetic_energy_fraction must be >= 0, not both 0");
  return p;
}

}  // namespace liftopt::dem
