#include "study/evaluation.hpp"
#include "study/ore.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <optional>
#include <set>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/files.hpp"
#include "core/text.hpp"
#include "study/progress.hpp"
#include "study/interactions.hpp"
#include "study/charge.hpp"
#include "core/units.hpp"
#include "core/error.hpp"
#include "optimizer/archive.hpp"
#include "dem/simulate.hpp"
#include "geometry/validity.hpp"
#include "objectives/empirical_power.hpp"
#include "objectives/objective_table.hpp"

namespace liftopt::study {
namespace {


nlohmann::json number(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); }

/// The standard error of the mean force per lifter of `lifters` (indices into o.lifters): the revolutions' means
/// over those lifters, batch means of them; NaN under two whole revolutions.
double lifter_force_stderr_N(const objectives::MillObjectives& o, const std::vector<std::size_t>& lifters) {
  if (lifters.empty()) return NAN;
  std::size_t revolutions = o.lifters[lifters.front()].mean_force_by_revolution_N.size();
  for (std::size_t i : lifters) revolutions = std::min(revolutions, o.lifters[i].mean_force_by_revolution_N.size());
  std::vector<double> per_revolution(revolutions, 0.0);
  for (std::size_t r = 0; r < revolutions; ++r)
    for (std::size_t i : lifters) per_revolution[r] += o.lifters[i].mean_force_by_revolution_N[r] / static_cast<double>(lifters.size());
  return dem::batch_means(per_revolution).stderr_;
}

void put(nlohmann::json& j, const std::string& key, const std::string& unit_suffix, const dem::Estimate& e) {
  j[key + unit_suffix] = number(e.mean);
  j[key + "_stderr" + unit_suffix] = number(e.stderr_);
}

/// The row of each lifter by its global number (row 0's lifters first).
std::vector<std::string> lifter_row_names(const MillSpec& c) {
  std::vector<std::string> out;
  for (const LiftersSpec& L : c.lifter_rows) out.insert(out.end(), std::max(0, L.count), L.name.empty() ? "lifters" : L.name);
  return out;
}

std::string describe_mill(const MillSpec& c, int particles) {
  std::ostringstream os;
  const auto g4 = [](double x) { return core::format_general(x, 4); };
  os << "mill " << g4(c.mill.diameter_m) << " m x " << g4(c.mill.length_m) << " m"
     << (c.mill.periodic_axial ? " (periodic slice)" : "") << ", " << g4(c.mill.speed_rpm) << " rpm ("
     << g4(c.mill.speed_fraction_critical) << " of critical), ";
  if (c.lifter_count() == 0) os << "no lifters";
  bool first = true;
  for (const LiftersSpec& L : c.lifter_rows) {
    if (L.count == 0) continue;
    os << (first ? "" : " + ") << (L.name.empty() ? "" : L.name + ": ");
    first = false;
    os << L.count << " " << L.profile << " lifters "
       << g4(geometry::profile_height_m(L.shape) * 1e3) << " x " << g4(geometry::profile_width_m(L.shape) * 1e3)
       << " mm";
    if (!L.name.empty() && L.first_lifter_angle_rad != 0) os << " from " << g4(core::rad_to_deg(L.first_lifter_angle_rad)) << " deg";
    if (std::isfinite(L.helical_pitch_m)) os << ", helical pitch " << g4(L.helical_pitch_m) << " m";
  }
  os << ", " << particles << " balls, contact model " << c.contact.model;
  return os.str();
}

/// Empirical power estimates beside the DEM (labelled as such; they do not see the lifters).
struct EmpiricalPower {
  double bulk_fill = 0, centroid_angle_deg = 0;
  double low_speed_W = NAN, torque_arm_W = NAN;
  objectives::BondPower bond;
  bool ok = false;
  std::optional<objectives::MorrellPower> morrell;  ///< within its fit's domain (J < 0.6, below critical speed)
};

/// Morrell's lumped loss factor for industrial mills: gross = no-load + k x charge-motion power.
constexpr double morrell_k = 1.26;

EmpiricalPower empirical_power(const MillSpec& c, const Evaluation& e) {
  EmpiricalPower out;
  const double R = c.mill.diameter_m / 2;
  out.bulk_fill = c.bulk_fill_fraction();
  if (!(out.bulk_fill > 0 && out.bulk_fill < 1)) return out;
  try {
    const double omega = core::rpm_to_rad_s(c.mill.speed_rpm);
    const double m = e.run.charge_mass_kg;
    const double theta = objectives::charge_angle_rad(out.bulk_fill);
    // beta: the DEM's measured angle between the downward vertical and the line from the axis to the charge's
    // centre of mass; the formulas take it as an input.
    const double beta = std::atan2(e.run.x_cm_m.mean, -e.run.y_cm_m.mean);
    out.centroid_angle_deg = core::rad_to_deg(beta);
    out.low_speed_W = objectives::low_speed_power_W(m, R, omega, theta, beta, out.bulk_fill);
    out.torque_arm_W = objectives::torque_arm_power_W(m, objectives::charge_centroid_radius_m(R, out.bulk_fill), beta, omega);
    out.bond = objectives::bond_ball_mill_power(c.mill.diameter_m, out.bulk_fill, std::min(c.mill.speed_fraction_critical, 1.19),
                                                c.largest_ball_diameter_m(), m);
    out.ok = true;
  } catch (const std::exception&) {
    out.ok = false;  // outside a formula's domain: no estimate, not an error of the run
  }
  if (out.ok && out.bulk_fill < 0.6 && c.mill.speed_fraction_critical < 1) {
    try {
      // rho_c: the charge's mass over its bulk volume J pi R^2 L, as Morrell's charge density
      const double rho_c = e.run.charge_mass_kg / (out.bulk_fill * core::pi * R * R * c.mill.length_m);
      out.morrell = objectives::morrell_charge_power(R, c.mill.length_m, c.mill.speed_rpm / 60, c.mill.speed_fraction_critical,
                                                     out.bulk_fill, rho_c);
    } catch (const std::exception&) {
      out.morrell.reset();  // outside Morrell's fit (a slow, full mill): the other estimates stand
    }
  }
  return out;
}

}  // namespace

std::string format_duration(double s) {
  if (!std::isfinite(s)) return "forever";
  if (s < 120) return core::format_number(s, 3) + " s";
  if (s < 7200) return core::format_number(s / 60, 3) + " min";
  if (s < 2 * 86400) return core::format_number(s / 3600, 3) + " h";
  if (s < 2 * 365.25 * 86400) return core::format_number(s / 86400, 3) + " days";
  return core::format_number(s / (365.25 * 86400), 3) + " years";
}

RunPlan plan_run(const MillSpec& c, const MillCase& mc) {
  RunPlan plan;
  // One fill (the run repeats it with the same seed): its count and sizes set both the step and the cost.
  dem::Scene placed = mc.scene;
  std::vector<dem::Particle> filled = dem::fill_media(mc.scene, mc.seed);
  placed.particles.insert(placed.particles.end(), filled.begin(), filled.end());
  placed.media.clear();
  plan.particles = static_cast<int>(placed.particles.size());
  dem::Settings critical = mc.settings;
  critical.timestep_s = 0;
  critical.timestep_fraction = 1;  // the DEM's automatic step is this fraction of the critical one
  plan.critical_timestep_s = dem::automatic_timestep_s(placed, critical);
  plan.timestep_s = dem::automatic_timestep_s(placed, mc.settings);
  const std::string at = c.path + ": ";
  if (!(plan.timestep_s > 0 && std::isfinite(plan.timestep_s))) {
    plan.problems.push_back(at + "run: the time step came out as " + core::format_number(plan.timestep_s, 3) + " s (allowed: > 0 s)");
    return plan;
  }
  const double period_s = 2 * core::pi / mc.scene.mill_speed_rad_s;  // the speed is > 0 (config check)
  plan.settle_steps_max = mc.settings.settle_max_s / plan.timestep_s;
  plan.spinup_steps = mc.settings.spinup_revolutions * period_s / plan.timestep_s;
  plan.window_steps = mc.settings.measured_revolutions * period_s / plan.timestep_s;
  // Settling ends once the charge is at rest (about 0.4 s of the lab mill's 3.8 s), so the limit counts the
  // spin-up and the window, which always run in full; settling's cap is bounded on its own below.
  plan.particle_steps = plan.particles * (plan.spinup_steps + plan.window_steps);
  plan.expected_wall_s = plan.particle_steps / rate_particle_steps_per_s_per_thread;

  if (c.run.settings.timestep_s > 0) {
    const double ratio = c.run.settings.timestep_s / plan.critical_timestep_s;
    const std::string at_key = c.where("run.timestep_s") + ": ";
    const std::string what = "run.timestep_s: " + core::format_number(c.run.settings.timestep_s, 3) + " s is " + core::format_number(ratio, 3) +
                             " of the critical time step " + core::format_number(plan.critical_timestep_s, 3) + " s (" +
                             (std::holds_alternative<dem::HertzMindlin>(mc.scene.contact) ? "Rayleigh time of the smallest ball"
                                                                                           : "sqrt(m_min / k_max)") + ")";
    // Above the critical step the explicit integrator is unstable (energy grows without bound); above 0.35 the
    // results depend on the step (the same bound as run.timestep_safety_factor's warning).
    if (ratio > 1)
      plan.problems.push_back(at_key + what + ": the run would be unstable (allowed: <= " + core::format_number(plan.critical_timestep_s, 3) +
                              " s; without run.timestep_s the step is run.timestep_safety_factor x the critical one)");
    else if (ratio > 0.35)
      plan.warnings.push_back(at_key + "warning: " + what + ", above 0.35 of it: results may depend on the step");
  }
  if (!(plan.window_steps >= 1))
    plan.problems.push_back(c.where("run.measured_revolutions") + ": run.measured_revolutions: the measured window of " + core::format_number(c.run.settings.measured_revolutions, 3) +
                            " revolutions is " + core::format_number(plan.window_steps, 3) + " time steps (allowed: at least 1 step)");
  if (!(plan.particle_steps <= c.run.max_particle_steps)) {
    std::ostringstream os;
    os << c.where("run.max_particle_steps") << ": run.max_particle_steps: the run would take " << core::format_number(plan.particle_steps, 3) << " particle-steps ("
       << plan.particles << " balls x " << core::format_number(plan.spinup_steps + plan.window_steps, 3) << " steps of "
       << core::format_number(plan.timestep_s, 3) << " s for " << core::format_number(c.run.settings.spinup_revolutions, 3) << " + "
       << core::format_number(c.run.settings.measured_revolutions, 3) << " revolutions, before settling), about "
       << format_duration(plan.expected_wall_s) << " on one thread at " << core::format_number(rate_particle_steps_per_s_per_thread, 2)
       << " particle-steps/s (allowed: <= " << core::format_number(c.run.max_particle_steps, 3)
       << "; raise run.max_particle_steps to run it anyway)";
    plan.problems.push_back(os.str());
  } else if (!(plan.particles * plan.settle_steps_max <= c.run.max_particle_steps)) {
    plan.problems.push_back(c.where("run.settle_max_s") + ": run.settle_max_s: settling may take up to " + core::format_number(plan.settle_steps_max, 3) +
                            " steps of " + core::format_number(plan.timestep_s, 3) + " s, " +
                            core::format_number(plan.particles * plan.settle_steps_max, 3) + " particle-steps (allowed: <= run.max_particle_steps = " +
                            core::format_number(c.run.max_particle_steps, 3) + "; lower run.settle_max_s)");
  }
  return plan;
}

std::string EnergyCheck::message() const {
  return "energy balance misses by " + core::format_number(100 * mismatch, 3) + " % of the walls' work (tolerance " +
         core::format_number(100 * tolerance, 3) + " %, run.energy_balance_tolerance)";
}

EnergyCheck check_energy_balance(const MillSpec& c, const dem::RunRecord& r) {
  EnergyCheck e;
  e.mismatch = r.energy_balance_error;
  e.tolerance = c.run.energy_balance_tolerance;
  e.allowed = c.run.allow_energy_mismatch;
  e.ok = std::abs(e.mismatch) <= e.tolerance;  // false for NaN too
  return e;
}

void check_run_plan(const MillSpec& config) {
  if (const RunPlan plan = plan_run(config, build_mill_case(config)); !plan.problems.empty()) throw core::InputError(plan.problems);
}

std::vector<std::string> layout_problems(const MillSpec& config) {
  std::vector<std::string> problems;
  for (const auto& f : geometry::check_validity(config.mill_geometry(), config.validity_limits()).findings)
    if (f.severity == geometry::Severity::error) problems.push_back(config.path + ": invalid layout [" + f.rule + "]: " + f.message);
  return problems;
}

std::vector<StopTarget> stop_targets(const MillSpec& c) {
  std::vector<StopTarget> out;
  const SearchSpec& S = c.search;
  if (S.objectives.empty()) {
    if (c.run.target_relative_stderr > 0) out.push_back({"net_power", c.run.target_relative_stderr});
    return out;
  }
  for (const ObjectiveSpec& o : S.objectives) {
    double x = c.run.target_relative_stderr;
    if (S.target_relative_stderr > 0) x = S.target_relative_stderr;
    if (auto it = S.objective_target_relative_stderr.find(o.name); it != S.objective_target_relative_stderr.end()) x = it->second;
    if (x > 0 && std::none_of(out.begin(), out.end(), [&](const StopTarget& t) { return t.objective == o.name; }))
      out.push_back({o.name, x});
  }
  return out;
}

namespace {

/// The key that set an objective's stop target (stop_targets' order of precedence).
std::string target_key(const MillSpec& c, const std::string& objective) {
  if (c.search.objective_target_relative_stderr.count(objective)) return "search.target_relative_stderr." + objective;
  if (!c.search.objectives.empty() && c.search.target_relative_stderr > 0) return "search.target_relative_stderr";
  return "run.target_relative_stderr";
}

std::string counts_text(const std::vector<int>& counts) {
  std::string s;
  for (const int n : counts)
    if (n > 0) s += (s.empty() ? "" : " and ") + std::to_string(n);
  return s;
}

}  // namespace

std::vector<std::string> unreachable_stop_targets(const MillSpec& c, bool lifters_vary,
                                                  const std::function<std::string(const std::string&)>& where,
                                                  const std::string& fidelity_level) {
  std::vector<std::string> out;
  const std::vector<StopTarget> targets = stop_targets(c);
  if (targets.empty()) return out;
  // The window of an adaptive run is whole revolutions, at most floor(run.measured_revolutions) (dem/simulate.cpp).
  const double asked = c.run.settings.measured_revolutions;
  const int max_revs = static_cast<int>(std::floor(asked));
  const std::string key = "run.measured_revolutions", got = "(got " + core::format_general(asked, 10);
  const std::string at = where(key) + ": " + key + ": ";
  // What is allowed, said for where it is changed: the config itself, or a [search.fidelities] level's table, whose
  // entries are quoted keys and which sets no search.* key (a search target holds at every level).
  const auto allowed = [&](int at_least, const std::string& target, const std::string& otherwise) {
    const std::string n = std::to_string(at_least);
    if (fidelity_level.empty()) return "; allowed: at least " + n + ", or " + otherwise + ")";
    const std::string table = "search.fidelities." + fidelity_level;
    std::string s = "; allowed: at least " + n + ": in " + table + ", set \"" + key + "\" = " + n + " or more";
    if (target.rfind("run.", 0) == 0)
      s += ", or \"" + target + "\" = 0 for fixed-length runs at this level";
    else
      s += " (" + target + " holds at every level: a level sets no search.* key)";
    return s + ")";
  };
  if (max_revs < stop_first_revolution) {
    const StopTarget& t = targets.front();
    const std::string target = target_key(c, t.objective);
    out.push_back(at + "the run can stop early only at the end of measured revolution " + std::to_string(stop_first_revolution) +
                  " or later, so a maximum of " + core::counted(max_revs, "whole revolution", "whole revolutions") + " always runs in full and " +
                  target + " = " + core::format_general(t.relative_stderr, 6) + " can never end it " + got +
                  allowed(stop_first_revolution, target, "no target for a fixed-length run"));
    return out;
  }
  std::vector<int> counts;
  for (const LiftersSpec& row : c.lifter_rows) counts.push_back(row.count);
  const int per_rev = pitch_batches_per_revolution(counts);
  std::string whole_revolution_targets;  // the pitch-batched targets a liner of one batch a revolution can never meet
  for (const StopTarget& t : targets) {
    const objectives::ObjectiveInfo* info = objectives::find_objective(t.objective);
    if (!info) continue;
    const std::string target_set = target_key(c, t.objective);
    const std::string target = target_set + " = " + core::format_general(t.relative_stderr, 6);
    // The grinding figures' spread comes from each whole revolution's collision spectra (objectives/grinding):
    // one batch a revolution, whatever the liner.
    if (info->needs_ore && max_revs < stop_min_batches) {
      out.push_back(at + std::string(info->name) + "'s standard error comes from whole revolutions (one batch each, from that revolution's "
                    "collision spectra) and a run stops on it only from " + std::to_string(stop_min_batches) + " batches, so a maximum of " +
                    core::counted(max_revs, "revolution", "revolutions") + " can never meet " + target + " " + got +
                    allowed(stop_min_batches, target_set, "no target for " + std::string(info->name)));
    } else if (!info->needs_ore && !lifters_vary && per_rev == 1 && max_revs < stop_min_batches) {
      whole_revolution_targets += (whole_revolution_targets.empty() ? "" : ", ") + std::string(info->name) + " (" + target + ")";
    }
  }
  if (!whole_revolution_targets.empty())
    out.push_back(at + "lifter count " + counts_text(counts) + " repeats only over a whole revolution (no divisor from 2 to 8), so the " +
                  "standard errors have one batch a revolution, and a run stops only from " + std::to_string(stop_min_batches) +
                  " batches: a maximum of " + std::to_string(max_revs) + " revolutions can never meet the targets of " + whole_revolution_targets +
                  " " + got + "; allowed: at least " + std::to_string(stop_min_batches) + ", or a lifter count with a divisor from 2 to 8)");
  return out;
}

void check_stop_targets_reachable(const MillSpec& c) {
  const auto where = [&](const std::string& key) { return c.where(key); };
  if (auto p = unreachable_stop_targets(c, false, where); !p.empty()) throw core::InputError(p);
}

std::vector<std::string> check_search_stop_targets(const MillSpec& c) {
  bool lifters_vary = false;
  for (const SearchVariable& v : c.search.variables)
    for (const LiftersSpec& r : c.lifter_rows)
      lifters_vary = lifters_vary || v.key == (r.name.empty() ? "lifters.count" : "lifters." + r.name + ".count");
  if (!lifters_vary) {
    check_stop_targets_reachable(c);
    return {};
  }
  const int max_revs = static_cast<int>(std::floor(c.run.settings.measured_revolutions));
  const std::vector<StopTarget> targets = stop_targets(c);
  const bool pitch_batched = std::any_of(targets.begin(), targets.end(), [](const StopTarget& t) {
    const objectives::ObjectiveInfo* info = objectives::find_objective(t.objective);
    return info && !info->needs_ore;
  });
  if (!pitch_batched || max_revs >= stop_min_batches || max_revs < stop_first_revolution) return {};
  std::set<int> whole_revolution_counts;  // a design's count of one row, the other rows as the config has them
  for (const SearchVariable& v : c.search.variables)
    for (std::size_t row = 0; row < c.lifter_rows.size(); ++row) {
      const LiftersSpec& r = c.lifter_rows[row];
      if (v.key != (r.name.empty() ? "lifters.count" : "lifters." + r.name + ".count")) continue;
      std::vector<double> values;
      if (v.kind == SearchVariable::Kind::categorical) {
        for (const Node& n : v.choice_values)
          if (auto x = n.as_double()) values.push_back(*x);
      } else {
        for (double x = std::ceil(v.min); x <= v.max && values.size() < 100000; ++x) values.push_back(x);
      }
      for (const double x : values) {
        std::vector<int> counts;
        for (const LiftersSpec& l : c.lifter_rows) counts.push_back(l.count);
        counts[row] = static_cast<int>(x);
        if (pitch_batches_per_revolution(counts) == 1) whole_revolution_counts.insert(counts[row]);
      }
    }
  if (whole_revolution_counts.empty()) return {};
  std::string examples;
  int shown = 0;
  for (const int n : whole_revolution_counts)
    if (shown++ < 4) examples += (examples.empty() ? "" : ", ") + std::to_string(n);
  if (whole_revolution_counts.size() > 4) examples += ", ...";
  return {c.where("run.measured_revolutions") + ": warning: run.measured_revolutions: designs with lifter count " + examples +
          " repeat only over a whole revolution (no divisor from 2 to 8), so their standard errors have one batch a revolution "
          "and a run stops only from " + std::to_string(stop_min_batches) + " batches: with a maximum of " + std::to_string(max_revs) +
          " revolutions those designs always run all " + std::to_string(max_revs) + " (at least " + std::to_string(stop_min_batches) +
          " lets them stop early)"};
}

bool precision_reached(const objectives::MillObjectives& o, const std::vector<StopTarget>& targets) {
  for (const StopTarget& t : targets) {
    const objectives::ObjectiveInfo* info = objectives::find_objective(t.objective);
    if (!info) return false;
    const dem::Estimate x = info->value(o);
    if (!std::isfinite(x.mean) || !std::isfinite(x.stderr_) || x.batches < stop_min_batches) return false;
    if (!(x.stderr_ * dem::student_t_one_sigma(x.batches - 1) <= t.relative_stderr * std::abs(x.mean))) return false;
  }
  return true;
}

Evaluation evaluate_config(const MillSpec& config, bool show_progress, int picture_frames) {
  ProgressOptions p;
  p.mode = show_progress ? ProgressOptions::Mode::automatic : ProgressOptions::Mode::none;
  return evaluate_config(config, p, picture_frames);
}

Evaluation evaluate_config(const MillSpec& config, const ProgressOptions& progress, int picture_frames) {
  // An invalid layout is never simulated.
  if (auto problems = layout_problems(config); !problems.empty()) throw core::InputError(problems);
  Evaluation e;
  e.mill_case = build_mill_case(config);
  e.mill_case.settings.final_revolution_frames = picture_frames;
  // A run too long to finish, or unstable, is refused before its first step; the plan's particle count and time
  // step also scale the progress lines.
  const RunPlan plan = plan_run(config, e.mill_case);
  if (!plan.problems.empty()) throw core::InputError(plan.problems);
  for (const auto& w : plan.warnings) std::cerr << "liftopt: " << w << '\n';
  RunScale scale;
  scale.particles = plan.particles;
  scale.timestep_s = plan.timestep_s;
  const ProgressReporter reporter(progress, core::stderr_is_terminal(), scale);
  // Adaptive length: at each whole revolution of the window the objectives of the revolutions so far (the kernel's
  // estimates, the samples, snapshots and collisions measured) against the targets; computing them once a
  // revolution costs milliseconds against the revolution's seconds.
  const std::vector<StopTarget> targets = stop_targets(config);
  const dem::Scene& scene = e.mill_case.scene;
  // Never on one revolution: its lifter-pitch batches cannot see how one revolution differs from the next (the
  // revolutions' own scatter, which window_estimate falls back on from two on), so a first revolution's error can
  // be too small. The grinding objectives are computed as the report computes them (a PBM costs milliseconds).
  const dem::StopTest stop = [&](const dem::RunRecord& so_far) {
    if (so_far.measured_revolutions < stop_first_revolution - 0.5) return false;  // whole revolutions, a hair under from the steps
    objectives::MillObjectives o = objectives::compute_objectives(so_far, scene);
    add_grinding(o, config, so_far);
    return precision_reached(o, targets);
  };
  e.run = dem::simulate(e.mill_case.scene, e.mill_case.settings, e.mill_case.seed, reporter.progress(), targets.empty() ? nullptr : &stop);
  reporter.finish();
  e.objectives = objectives::compute_objectives(e.run, e.mill_case.scene);
  add_grinding(e.objectives, config, e.run);
  if (const EnergyCheck energy = check_energy_balance(config, e.run); !energy.ok)
    std::cerr << "liftopt: " << config.path << ": warning: " << energy.message() << ": the run is numerically suspect\n";
  return e;
}

nlohmann::json evaluation_json(const MillSpec& c, const Evaluation& e) {
  const dem::RunRecord& r = e.run;
  const objectives::MillObjectives& o = e.objectives;
  nlohmann::json j;
  j["config"] = c.path;
  j["liftopt_version"] = optimizer::liftopt_build();
  j["seed"] = e.mill_case.seed;
  for (const objectives::ObjectiveInfo& row : objectives::objective_table()) {
    const dem::Estimate x = row.value(o);
    j[std::string(row.json_key)] = number(x.mean);
    j[std::string(row.json_stderr_key)] = number(x.stderr_);
  }
  // the diagnostics beside the objectives, under keys of the same pattern
  put(j, "net_power_work", "_W", o.net_power_work_W);
  put(j, "torque", "_Nm", r.torque_N_m);
  put(j, "translational_energy", "_J", r.translational_energy_J);
  put(j, "rotational_energy", "_J", r.rotational_energy_J);
  put(j, "dissipation", "_W", r.dissipation_W);
  put(j, "rigid_fraction", "", o.rigid_fraction);
  put(j, "shoulder_angle", "_deg", o.shoulder_angle_deg);
  put(j, "toe_angle", "_deg", o.toe_angle_deg);
  put(j, "charge_angle", "_deg", o.charge_angle_deg);
  put(j, "relative_lifting_height", "", o.relative_lifting_height);
  j["regime"] = std::string(objectives::regime_name(o.regime));
  j["regime_reason"] = o.regime_reason;
  j["contacts_per_s"] = number(o.contacts_per_s);
  j["contacts_stderr_per_s"] = number(o.contacts_per_s_stderr);
  j["timestep_s"] = r.timestep_s;
  j["rayleigh_time_s"] = number(r.rayleigh_time_s);
  j["steps"] = r.steps;
  j["measured_steps"] = r.measured_steps;
  j["particles"] = r.particles;
  j["threads"] = r.threads;
  j["particle_steps_per_second"] = number(r.particle_steps_per_second);
  j["wall_seconds"] = number(r.wall_seconds);
  // the measured window alone (no filling, settling or spin-up): the phase LIGGGHTS' rate is taken over in
  // bench/liggghts/cross_check.sh
  j["measured_wall_seconds"] = number(r.measured_wall_seconds);
  j["measured_particle_steps_per_second"] = number(r.measured_particle_steps_per_second);
  j["measured_time_s"] = r.measured_time_s;
  // how long the run was and why: fixed, or adaptive (run.target_relative_stderr, search.target_relative_stderr)
  {
    const bool fixed = r.stop_reason == dem::StopReason::fixed_length;
    nlohmann::json length{{"stop_reason", std::string(dem::stop_reason_name(r.stop_reason))},
                          {"spinup_revolutions", r.spinup_revolutions},
                          {"measured_revolutions", r.measured_revolutions},
                          // an adaptive run runs whole revolutions: its bounds as the kernel applies them
                          {"spinup_revolutions_max", fixed ? c.run.settings.spinup_revolutions : std::ceil(c.run.settings.spinup_revolutions)},
                          {"measured_revolutions_max", fixed ? c.run.settings.measured_revolutions : std::floor(c.run.settings.measured_revolutions)},
                          {"batches_per_revolution", r.batches_per_revolution}};
    nlohmann::json targets = nlohmann::json::object();
    for (const StopTarget& t : stop_targets(c)) targets[t.objective] = t.relative_stderr;
    length["target_relative_stderr"] = targets;
    j["run_length"] = length;
  }
  j["charge_mass_kg"] = r.charge_mass_kg;
  j["energy_balance"] = {{"wall_work_J", r.wall_work_J}, {"dissipated_J", r.dissipated_total_J},
                         {"delta_mechanical_energy_J", r.delta_mechanical_energy_J},
                         {"relative_error", number(r.energy_balance_error)}};
  const EnergyCheck energy = check_energy_balance(c, r);
  j["energy_balance"]["ok"] = energy.ok;
  j["energy_balance"]["tolerance"] = energy.tolerance;
  j["energy_balance"]["allow_mismatch"] = energy.allowed;
  nlohmann::json dissipation;
  for (int m = 0; m < dem::mechanism_count; ++m)
    for (int k = 0; k < dem::pair_kind_count; ++k)
      dissipation[std::string(dem::mechanism_names[m])][std::string(dem::pair_kind_names[k])] =
          r.measured_time_s > 0 ? r.dissipated_J[m][k] / r.measured_time_s : 0.0;
  j["dissipation_by_mechanism_and_pair_W"] = dissipation;
  auto forces = [](const objectives::ForceStats& f) {
    return nlohmann::json{{"mean_normal_N", number(f.mean_normal_N)}, {"p95_normal_N", number(f.p95_normal_N)},
                          {"p99_normal_N", number(f.p99_normal_N)}, {"mean_tangential_N", number(f.mean_tangential_N)},
                          {"p95_tangential_N", number(f.p95_tangential_N)}, {"p99_tangential_N", number(f.p99_tangential_N)},
                          {"tangential_over_normal", number(f.tangential_over_normal)}, {"samples", f.samples}};
  };
  j["contact_forces"] = {{"ball_ball", forces(o.forces_ball_ball)}, {"ball_wall", forces(o.forces_ball_wall)}};
  nlohmann::json lifters = nlohmann::json::array();
  const std::vector<std::string> row_of = lifter_row_names(c);
  for (std::size_t i = 0; i < o.lifters.size(); ++i) {
    const auto& l = o.lifters[i];
    nlohmann::json x{{"mean_force_N", number(l.mean_force_N)}, {"mean_force_stderr_N", number(lifter_force_stderr_N(o, {i}))},
                     {"peak_force_N", number(l.peak_force_N)},
                     {"impact_power_W", number(l.impact_power_W)},
                     {"impact_power_per_face_area_W_m2", number(l.impact_power_per_face_area_W_m2)}};
    if (c.lifter_rows_given && i < row_of.size()) x["row"] = row_of[i];  // [[lifters]]: which row the lifter is in
    lifters.push_back(x);
  }
  j["lifter_loads"] = lifters;
  nlohmann::json spectrum = nlohmann::json::array();
  for (const auto& b : o.collision_spectrum)
    if (b.collisions_per_s > 0)
      spectrum.push_back({{"lower_J", b.lower_J}, {"upper_J", b.upper_J}, {"collisions_per_s", b.collisions_per_s}});
  j["collision_energy_spectrum"] = spectrum;
  // the same collisions by material pair ("steel/steel", "ore/steel", a wall's "liner/steel")
  nlohmann::json by_pair = nlohmann::json::object();
  for (const auto& m : o.collisions_by_material_pair) {
    nlohmann::json bins = nlohmann::json::array();
    for (const auto& b : m.spectrum)
      if (b.collisions_per_s > 0) bins.push_back({{"lower_J", b.lower_J}, {"upper_J", b.upper_J}, {"collisions_per_s", b.collisions_per_s}});
    by_pair[m.pair] = {{"collisions_per_s", m.collisions_per_s},
                       {"collisions_stderr_per_s", number(m.collisions_per_s_stderr)},
                       {"milling_rate_J_per_contact", number(m.milling_rate_J_per_contact.mean)},
                       {"milling_rate_stderr_J_per_contact", number(m.milling_rate_J_per_contact.stderr_)},
                       {"impact_energy_rate_W", number(m.impact_energy_rate_W.mean)},
                       {"impact_energy_rate_stderr_W", number(m.impact_energy_rate_W.stderr_)},
                       {"collision_energy_spectrum", bins}};
  }
  j["collisions_by_material_pair"] = by_pair;
  j["collision_log_truncated"] = r.collisions_truncated;
  j["material_pairs"] = pairs_json(e.mill_case.scene);
  j["charge_by_size"] = charge_json(c);
  const EmpiricalPower emp = empirical_power(c, e);
  if (emp.ok)
    j["empirical_power_estimates"] = {{"bulk_fill_fraction", emp.bulk_fill}, {"charge_angle_from_vertical_deg", emp.centroid_angle_deg},
                                      {"low_speed_seed002_eq1_W", number(emp.low_speed_W)},
                                      {"torque_arm_seed004_eq12_W", number(emp.torque_arm_W)},
                                      {"bond_rowland_kjos_W", number(emp.bond.power_W)},
                                      {"bond_within_validity", emp.bond.within_validity}};
  if (emp.ok && emp.morrell) {
    auto& m = j["empirical_power_estimates"];
    m["morrell_charge_motion_W"] = number(emp.morrell->net_power_W);
    m["morrell_k"] = morrell_k;
    m["morrell_toe_angle_deg"] = core::rad_to_deg(emp.morrell->toe_angle_rad);
    m["morrell_shoulder_angle_deg"] = core::rad_to_deg(emp.morrell->shoulder_angle_rad);
  }
  j["net_power_per_length_W_m"] = number(o.net_power_W.mean / c.mill.length_m);
  j["net_power_per_length_stderr_W_m"] = number(o.net_power_W.stderr_ / c.mill.length_m);
  if (c.mill.belly_length_m > 0) {
    j["belly_length_m"] = c.mill.belly_length_m;
    j["net_power_whole_mill_W"] = number(o.net_power_W.mean / c.mill.length_m * c.mill.belly_length_m);
    j["net_power_whole_mill_stderr_W"] = number(o.net_power_W.stderr_ / c.mill.length_m * c.mill.belly_length_m);
  }
  return j;
}

std::string evaluation_report(const MillSpec& c, const Evaluation& e) {
  const dem::RunRecord& r = e.run;
  const objectives::MillObjectives& o = e.objectives;
  std::ostringstream os;
  os << "liftopt evaluate " << c.path << "\n  " << describe_mill(c, r.particles) << "\n";
  os << "  time step " << core::format_number(r.timestep_s, 3) << " s";
  if (r.rayleigh_time_s > 0) os << " (" << core::format_number(r.timestep_s / r.rayleigh_time_s, 2) << " of the Rayleigh time)";
  os << ", " << r.steps << " steps, " << core::format_number(r.particle_steps_per_second / 1e6, 3)
     << " M particle-steps/s on " << r.threads << " thread(s), wall time " << core::format_number(r.wall_seconds, 3) << " s\n";
  if (r.stop_reason == dem::StopReason::fixed_length) {
    const double revolutions = c.run.settings.measured_revolutions;
    // The batch means are over whole revolutions (dem/simulate.cpp): under two there is no spread to give.
    const bool has_stderr = std::isfinite(r.net_power_W.stderr_);
    os << "  measured " << core::format_number(r.measured_time_s, 3) << " s (" << core::format_general(revolutions, 6)
       << (revolutions == 1 ? " revolution" : " revolutions") << " after " << core::format_general(c.run.settings.spinup_revolutions, 6)
       << " of spin-up); " << (has_stderr ? std::string_view("± is one standard error over revolutions") : no_standard_errors)
       << "\n";
  } else {
    os << "  measured " << core::format_number(r.measured_time_s, 3) << " s (" << core::format_general(r.measured_revolutions, 6)
       << (std::abs(r.measured_revolutions - 1) < 1e-3 ? " revolution" : " revolutions") << " of at most " << core::format_general(std::floor(c.run.settings.measured_revolutions), 6) << " after "
       << core::format_general(r.spinup_revolutions, 6) << " of spin-up): " << dem::stop_reason_name(r.stop_reason) << ", target relative standard error";
    for (const StopTarget& t : stop_targets(c)) os << " " << t.objective << " " << core::format_number(100 * t.relative_stderr, 3) << " %";
    os << "; ± is one standard error over " << r.batches_per_revolution << " batches a revolution (at least the revolutions' own)\n";
  }
  os << charge_report(c) << pairs_report(e.mill_case.scene) << "\n";
  auto row = [&](const std::string& name, const dem::Estimate& x, const std::string& unit, int digits = 4) {
    os << "  " << std::left << std::setw(34) << name << std::setw(24) << core::format_estimate(x.mean, x.stderr_, digits) << unit << "\n";
  };
  // the objectives with their labels and units from the objective table, the diagnostics beside them; an
  // objective this layout does not place comes after the others
  std::vector<std::string_view> shown;
  auto objective_row = [&](std::string_view name) {
    const objectives::ObjectiveInfo& k = objectives::objective(name);
    row(std::string(k.report_label), k.value(o), std::string(k.report_unit));
    shown.push_back(k.name);
  };
  objective_row("net_power");
  row("net power (work of the walls)", o.net_power_work_W, "W");
  row("torque on the charge", r.torque_N_m, "N m");
  objective_row("kinetic_energy");
  row("  translational", r.translational_energy_J, "J");
  row("  rotational", r.rotational_energy_J, "J");
  objective_row("milling_rate");
  objective_row("impact_energy_rate");
  objective_row("cataracting_fraction");
  for (const objectives::ObjectiveInfo& k : objectives::objective_table())
    if (std::find(shown.begin(), shown.end(), k.name) == shown.end() && (!k.needs_ore || o.grinding)) objective_row(k.name);
  row("turning with the shell", o.rigid_fraction, "of mass");
  row("shoulder angle", o.shoulder_angle_deg, "deg ccw from 3 o'clock");
  row("toe angle", o.toe_angle_deg, "deg ccw from 3 o'clock");
  if (c.lifter_count() > 0)
    row("relative lifting height", o.relative_lifting_height, c.lifter_rows.size() > 1 ? "x tallest lifter height" : "x lifter height");
  row("dissipation rate", r.dissipation_W, "W");
  os << "  " << std::left << std::setw(34) << "contacts begun" << std::setw(24)
     << core::format_estimate(o.contacts_per_s, o.contacts_per_s_stderr, 4) << "per s\n";
  os << "  " << std::left << std::setw(34) << "regime" << objectives::regime_name(o.regime) << "  (" << o.regime_reason << ")\n";
  os << "\n  energy balance over the window: wall work " << core::format_number(r.wall_work_J, 4) << " J = dissipated "
     << core::format_number(r.dissipated_total_J, 4) << " J + change of mechanical energy "
     << core::format_number(r.delta_mechanical_energy_J, 3) << " J (mismatch " << core::format_number(100 * r.energy_balance_error, 2)
     << " % of the work; tolerance " << core::format_number(100 * c.run.energy_balance_tolerance, 3) << " %)\n";
  if (const EnergyCheck energy = check_energy_balance(c, e.run); !energy.ok)
    os << "  ENERGY BALANCE FAILED: " << energy.message() << ": the run is numerically suspect (a time step too long for "
       << "the contacts, or lost contacts); do not use its figures"
       << (energy.allowed ? " (run.allow_energy_mismatch = true: a search keeps it)" : "") << "\n";
  os << "  drive power " << core::format_number(o.net_power_W.mean, 4) << " W against dissipation rate "
     << core::format_number(r.dissipation_W.mean, 4) << " W\n";
  const auto& bb = o.forces_ball_ball;
  const auto& bw = o.forces_ball_wall;
  os << "  contact forces ball-ball: mean " << core::format_number(bb.mean_normal_N, 3) << " N, p95 " << core::format_number(bb.p95_normal_N, 3)
     << " N, p99 " << core::format_number(bb.p99_normal_N, 3) << " N, Ft/Fn " << core::format_number(bb.tangential_over_normal, 3) << "\n";
  os << "  contact forces ball-wall: mean " << core::format_number(bw.mean_normal_N, 3) << " N, p95 " << core::format_number(bw.p95_normal_N, 3)
     << " N, p99 " << core::format_number(bw.p99_normal_N, 3) << " N, Ft/Fn " << core::format_number(bw.tangential_over_normal, 3) << "\n";
  // per metre of mill length: what scales from a slice (or a lab mill) to a plant mill
  const double per_m = 1 / c.mill.length_m;
  os << "  net power per metre of mill length " << core::format_estimate(o.net_power_W.mean * per_m / 1e3, o.net_power_W.stderr_ * per_m / 1e3, 4)
     << " kW/m";
  if (c.mill.belly_length_m > 0)
    os << "; for the whole mill (belly length " << core::format_general(c.mill.belly_length_m, 4) << " m) "
       << core::format_estimate(o.net_power_W.mean * per_m * c.mill.belly_length_m / 1e3,
                                o.net_power_W.stderr_ * per_m * c.mill.belly_length_m / 1e3, 4)
       << " kW";
  os << "\n";
  if (const EmpiricalPower emp = empirical_power(c, e); emp.ok) {
    os << "  empirical estimates (not DEM; blind to lifters), per metre of mill length:\n"
       << "    seed 002 eq 1 " << core::format_number(emp.low_speed_W * per_m / 1e3, 3) << " kW/m, seed 004 eq 12 "
       << core::format_number(emp.torque_arm_W * per_m / 1e3, 3) << " kW/m (both with the DEM's charge angle "
       << core::format_number(emp.centroid_angle_deg, 3) << " deg from vertical, bulk fill " << core::format_number(100 * emp.bulk_fill, 3)
       << " %)\n    Bond (Rowland & Kjos, pinion) " << core::format_number(emp.bond.power_W * per_m / 1e3, 3) << " kW/m"
       << (emp.bond.within_validity ? "" : " (outside its validity range)") << "\n";
    if (emp.morrell)
      os << "    Morrell C-model charge motion " << core::format_number(emp.morrell->net_power_W * per_m / 1e3, 3) << " kW/m, x k = "
         << core::format_general(morrell_k, 3) << ": " << core::format_number(morrell_k * emp.morrell->net_power_W * per_m / 1e3, 3)
         << " kW/m (its toe " << core::format_number(core::rad_to_deg(emp.morrell->toe_angle_rad), 3) << " deg, shoulder "
         << core::format_number(core::rad_to_deg(emp.morrell->shoulder_angle_rad), 3) << " deg ccw from 3 o'clock)\n";
  }
  for (const auto& m : o.collisions_by_material_pair)
    os << "  collisions " << m.pair << ": " << core::format_estimate(m.collisions_per_s, m.collisions_per_s_stderr, 4) << " per s, milling rate "
       << core::format_estimate(m.milling_rate_J_per_contact.mean, m.milling_rate_J_per_contact.stderr_, 3) << " J per contact, impact energy "
       << core::format_estimate(m.impact_energy_rate_W.mean, m.impact_energy_rate_W.stderr_, 3) << " W\n";
  if (!o.lifters.empty()) {
    double mean = 0, peak = 0, wear = 0;
    std::vector<std::size_t> all;
    for (const auto& l : o.lifters) mean += l.mean_force_N / o.lifters.size(), peak = std::max(peak, l.peak_force_N),
                                   wear += l.impact_power_per_face_area_W_m2 / o.lifters.size(), all.push_back(all.size());
    os << "  lifter loads: mean force " << core::format_estimate(mean, lifter_force_stderr_N(o, all), 3) << " N per lifter, peak "
       << core::format_number(peak, 3)
       << " N, impact power " << core::format_number(wear, 3) << " W/m2 of face\n";
    if (c.lifter_rows_given) {
      // each row's own loads: a hi-lo liner's high bars carry more than its low ones
      const std::vector<std::string> row_of = lifter_row_names(c);
      for (const LiftersSpec& L : c.lifter_rows) {
        double m = 0, pk = 0, w = 0;
        int n = 0;
        std::vector<std::size_t> in_row;
        for (std::size_t i = 0; i < o.lifters.size() && i < row_of.size(); ++i)
          if (row_of[i] == L.name)
            m += o.lifters[i].mean_force_N, pk = std::max(pk, o.lifters[i].peak_force_N),
                w += o.lifters[i].impact_power_per_face_area_W_m2, ++n, in_row.push_back(i);
        if (n == 0) continue;
        os << "    row " << L.name << " (" << n << " lifters): mean force " << core::format_estimate(m / n, lifter_force_stderr_N(o, in_row), 3)
           << " N per lifter, peak "
           << core::format_number(pk, 3) << " N, impact power " << core::format_number(w / n, 3) << " W/m2 of face\n";
      }
    }
  }
  return os.str();
}

std::string time_series_csv(const Evaluation& e) {
  std::ostringstream os;
  os << "time_s,torque_Nm,power_W,power_work_W,kinetic_energy_J,rotational_energy_J,dissipation_W,contacts_ball_ball,"
        "contacts_ball_wall,collisions_begun,x_cm_m,y_cm_m\n";
  for (const dem::Sample& s : e.run.samples)
    os << core::format_full(s.time_s) << ',' << core::format_full(s.torque_N_m) << ',' << core::format_full(s.power_W) << ',' << core::format_full(s.power_work_W) << ',' << core::format_full(s.kinetic_energy_J) << ','
       << core::format_full(s.rotational_energy_J) << ',' << core::format_full(s.dissipation_W) << ',' << s.contacts_ball_ball << ',' << s.contacts_ball_wall << ','
       << s.collisions_begun << ',' << core::format_full(s.x_cm_m) << ',' << core::format_full(s.y_cm_m) << '\n';
  return os.str();
}

}  // namespace liftopt::study
