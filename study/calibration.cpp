#include "study/calibration.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "study/spec.hpp"
#include "study/evaluation.hpp"
#include "core/files.hpp"
#include "core/text.hpp"
#include "core/error.hpp"
#include "optimizer/archive.hpp"
#include "optimizer/local_minimise.hpp"
#include "optimizer/search.hpp"

namespace liftopt::study {
namespace {

namespace opt = liftopt::optimizer;

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

/// Splits one CSV line; double-quoted fields may hold commas and "" for a quote. Returns false on an unclosed quote.
bool split_csv(const std::string& line, std::vector<std::string>& fields) {
  fields.clear();
  std::string cur;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') cur += '"', ++i;
      else if (c == '"') quoted = false;
      else cur += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      fields.push_back(trim(cur));
      cur.clear();
    } else {
      cur += c;
    }
  }
  fields.push_back(trim(cur));
  return !quoted;
}

bool parse_double(const std::string& s, double& v) {
  try {
    std::size_t used = 0;
    v = std::stod(s, &used);
    return used == s.size() && std::isfinite(v);
  } catch (const std::exception&) {
    return false;
  }
}

/// Fields of a material that a calibration may fit, with their default search range. Stiffnesses and moduli
/// default to a decade either side of the config's value (on a log scale); the rest to physical ranges.
struct FittableField {
  const char* field;
  bool log_scale;
  double lower, upper;      ///< absolute bounds, or factors of the base value when relative
  bool relative;
};
constexpr FittableField fittable_fields[] = {
    {"friction", false, 0.05, 1.0, false},
    {"restitution", false, 0.1, 0.95, false},
    {"rolling_friction", false, 0.0, 0.1, false},
    {"poisson_ratio", false, 0.1, 0.45, false},
    {"kn_N_m", true, 0.1, 10.0, true},
    {"ks_N_m", true, 0.1, 10.0, true},
    {"youngs_modulus_Pa", true, 0.1, 10.0, true},
    {"shear_modulus_Pa", true, 0.1, 10.0, true},
    {"density_kg_m3", false, 0.5, 2.0, true},
};

std::string fittable_list() {
  std::string s;
  for (const auto& f : fittable_fields) s += (s.empty() ? "" : ", ") + std::string(f.field);
  return s;
}

/// The config's value of materials.NAME.FIELD (NaN when the field is unset).
double material_value(const MaterialSpec& m, const std::string& field) {
  const auto opt_or_nan = [](const std::optional<double>& v) { return v ? *v : std::numeric_limits<double>::quiet_NaN(); };
  if (field == "friction") return m.friction;
  if (field == "restitution") return m.restitution;
  if (field == "rolling_friction") return m.rolling_friction;
  if (field == "poisson_ratio") return opt_or_nan(m.poisson_ratio);
  if (field == "kn_N_m") return opt_or_nan(m.kn_N_m);
  if (field == "ks_N_m") return opt_or_nan(m.ks_N_m);
  if (field == "youngs_modulus_Pa") return opt_or_nan(m.youngs_modulus_Pa);
  if (field == "shear_modulus_Pa") return opt_or_nan(m.shear_modulus_Pa);
  if (field == "density_kg_m3") return m.density_kg_m3;
  return std::numeric_limits<double>::quiet_NaN();
}

std::string design_key(const std::vector<double>& values) {
  std::string k;
  for (double v : values) k += core::number_literal(v) + ";";
  return k;
}

std::vector<double> coordinates_of(const std::vector<FitParameter>& ps, const std::vector<double>& values) {
  std::vector<double> c;
  for (std::size_t i = 0; i < ps.size(); ++i) c.push_back(ps[i].coordinate(values[i]));
  return c;
}

std::vector<double> values_of(const std::vector<FitParameter>& ps, const std::vector<double>& coordinates) {
  std::vector<double> v;
  for (std::size_t i = 0; i < ps.size(); ++i) v.push_back(ps[i].value(coordinates[i]));
  return v;
}

nlohmann::json prediction_json(const SetupPrediction& p) {
  nlohmann::json j = {{"loss", p.loss}, {"loss_stderr", p.loss_stderr}, {"wall_s", p.wall_s}};
  for (const auto& e : p.power_W) j["power_W"].push_back({e.mean, e.stderr_});
  return j;
}

SetupPrediction prediction_from_json(const std::string& text) {
  SetupPrediction p;
  const auto j = nlohmann::json::parse(text, nullptr, false);
  if (!j.is_object() || !j.contains("power_W")) return p;
  // NaN (e.g. the standard error of a window of one batch) is stored by JSON as null: read it back as NaN.
  const auto number = [](const nlohmann::json& v) { return v.is_number() ? v.get<double>() : std::numeric_limits<double>::quiet_NaN(); };
  p.loss = j.contains("loss") ? number(j["loss"]) : 0.0;
  p.loss_stderr = j.contains("loss_stderr") ? number(j["loss_stderr"]) : 0.0;
  p.wall_s = j.contains("wall_s") ? number(j["wall_s"]) : 0.0;
  for (const auto& e : j["power_W"]) {
    dem::Estimate x;
    x.mean = number(e[0]);
    x.stderr_ = number(e[1]);
    p.power_W.push_back(x);
  }
  return p;
}

/// Text identifying a calibration (what is fitted, against what): a resumed archive must hold the same.
std::string calibration_definition(const CalibrationProblem& p, std::uint64_t seed) {
  std::ostringstream os;
  os.precision(17);
  std::ifstream in(p.config_path, std::ios::binary);
  const std::string contents((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // FNV-1a of the config text: an edited config is another fit
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : contents) h = (h ^ c) * 1099511628211ULL;
  os << "calibrate " << std::filesystem::absolute(p.config_path).lexically_normal().string() << " (contents " << std::hex << h
     << std::dec << "), seed " << seed << "\n";
  for (const auto& o : p.base_overrides) os << "set " << o << "\n";
  for (const auto& f : p.parameters) os << "fit " << f.name() << " [" << f.lower << ", " << f.upper << "]" << (f.log_scale ? " log" : "") << "\n";
  for (const auto& s : p.setups) {
    os << "setup " << s.label << ":";
    for (const auto& o : s.overrides) os << " " << o;
    os << " measured " << s.measured_W << " W\n";
  }
  return os.str();
}


/// One GP per setup on its simulated net power over the (unit-scaled) parameter space. Emulating the powers, which
/// vary smoothly and nearly linearly with a material parameter, and not the loss, whose square makes a narrow
/// valley a GP of a few points misplaces, is the usual way of calibrating expensive simulators (Kennedy &
/// O'Hagan 2001).
struct PowerEmulators {
  std::vector<std::vector<double>> unit;     ///< the simulated parameter sets, scaled to [0, 1]
  std::vector<SetupPrediction> simulated;    ///< what the DEM gave there
  std::vector<opt::GaussianProcess> gp;      ///< per setup
  const CalibrationProblem* problem = nullptr;

  /// The loss of the emulators' posterior-mean powers at unit point u.
  double loss(const std::vector<double>& u) const {
    const Eigen::Map<const Eigen::VectorXd> q(u.data(), static_cast<Eigen::Index>(u.size()));
    double l = 0;
    for (std::size_t s = 0; s < gp.size(); ++s) {
      const double m = problem->setups[s].measured_W;
      const double r = (gp[s].predict(q).mean - m) / m;
      l += r * r / static_cast<double>(gp.size());
    }
    return l;
  }
};

std::vector<double> to_unit(const std::vector<opt::Variable>& variables, const std::vector<double>& coords) {
  std::vector<double> u(coords.size());
  for (std::size_t k = 0; k < coords.size(); ++k) {
    const auto& c = std::get<opt::Continuous>(variables[k].domain);
    u[k] = (coords[k] - c.lower) / (c.upper - c.lower);
  }
  return u;
}

std::vector<double> from_unit(const std::vector<opt::Variable>& variables, const std::vector<double>& u) {
  std::vector<double> coords(u.size());
  for (std::size_t k = 0; k < u.size(); ++k) {
    const auto& c = std::get<opt::Continuous>(variables[k].domain);
    coords[k] = c.lower + u[k] * (c.upper - c.lower);
  }
  return coords;
}

PowerEmulators fit_emulators(const CalibrationProblem& problem, const std::vector<opt::Variable>& variables,
                             const std::vector<opt::EvaluationRecord>& records, std::uint64_t seed) {
  PowerEmulators e;
  e.problem = &problem;
  const std::size_t d = variables.size(), n_setups = problem.setups.size();
  for (const auto& r : records) {
    if (r.status != opt::Status::ok) continue;
    SetupPrediction p = prediction_from_json(r.extra_json);
    if (p.power_W.size() != n_setups) continue;
    bool finite = true;
    for (const auto& x : p.power_W) finite = finite && std::isfinite(x.mean);
    if (!finite) continue;
    e.unit.push_back(to_unit(variables, r.design.values));
    e.simulated.push_back(p);
  }
  if (e.unit.size() < 2) throw core::RunError("calibrate: fewer than 2 parameter sets simulated successfully; each failed set's error is on its progress line");
  const auto n = static_cast<Eigen::Index>(e.unit.size());
  Eigen::MatrixXd x(n, static_cast<Eigen::Index>(d));
  for (Eigen::Index i = 0; i < n; ++i)
    for (std::size_t k = 0; k < d; ++k) x(i, static_cast<Eigen::Index>(k)) = e.unit[static_cast<std::size_t>(i)][k];
  for (std::size_t s = 0; s < n_setups; ++s) {
    Eigen::VectorXd y(n), noise(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      const dem::Estimate& est = e.simulated[static_cast<std::size_t>(i)].power_W[s];
      y[i] = est.mean;
      noise[i] = std::isfinite(est.stderr_) ? est.stderr_ * est.stderr_ : 0.0;
    }
    opt::GpFitOptions g;
    g.seed = seed + s;
    e.gp.push_back(opt::GaussianProcess::fit(x, y, noise, g));
  }
  return e;
}

/// The loss minimum of the emulated powers, minimised with NLopt from the best evaluated points and the centre.
std::vector<double> emulated_optimum(const CalibrationProblem& problem, const std::vector<opt::Variable>& variables,
                                     const std::vector<opt::EvaluationRecord>& stored, std::uint64_t seed) {
  const PowerEmulators e = fit_emulators(problem, variables, stored, seed);
  const std::size_t d = variables.size();
  std::vector<std::size_t> order(e.unit.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return e.simulated[a].loss < e.simulated[b].loss; });
  std::vector<std::vector<double>> starts = {std::vector<double>(d, 0.5)};
  for (std::size_t i = 0; i < std::min<std::size_t>(3, order.size()); ++i) starts.push_back(e.unit[order[i]]);
  opt::LocalMinimum best;
  best.value = std::numeric_limits<double>::infinity();
  const std::function<double(const std::vector<double>&)> f = [&](const std::vector<double>& u) { return e.loss(u); };
  for (const auto& s : starts) {
    const opt::LocalMinimum m = opt::minimise_bounded(f, std::vector<double>(d, 0.0), std::vector<double>(d, 1.0), s, 200);
    if (m.value < best.value) best = m;
  }
  return from_unit(variables, best.x);
}

}  // namespace

std::string FitParameter::name() const {
  std::string s;
  for (const auto& k : keys) s += (s.empty() ? "" : "+") + k;
  return s;
}

std::vector<MeasuredSetup> read_measured_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw core::InputError(path + ": cannot open the measured-power file");
  std::vector<std::string> problems, header, fields;
  std::vector<MeasuredSetup> setups;
  int measured_col = -1, reference_col = -1, label_col = -1;
  int line_no = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_no;
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    if (!split_csv(t, fields)) {
      problems.push_back(path + ":" + std::to_string(line_no) + ": unclosed double quote");
      continue;
    }
    if (header.empty()) {
      header = fields;
      if (!header.empty() && header[0].rfind("\xEF\xBB\xBF", 0) == 0) header[0] = header[0].substr(3);  // a spreadsheet's UTF-8 mark
      for (std::size_t c = 0; c < header.size(); ++c)
        for (std::size_t k = 0; k < c; ++k)
          if (header[c] == header[k])
            problems.push_back(path + ":" + std::to_string(line_no) + ": column " + std::to_string(c + 1) + " '" + header[c] +
                               "' repeats column " + std::to_string(k + 1));
      for (int c = 0; c < static_cast<int>(header.size()); ++c) {
        const std::string& h = header[static_cast<std::size_t>(c)];
        if (h == "measured_net_power_W") measured_col = c;
        else if (h == "reference_predicted_W") reference_col = c;
        else if (h == "setup") label_col = c;
        else if (h.empty() || h.find('.') == std::string::npos)
          problems.push_back(path + ":" + std::to_string(line_no) + ": column " + std::to_string(c + 1) + " '" + h +
                             "': expected a config key such as lifters.count or media.small.count, or one of setup, "
                             "measured_net_power_W, reference_predicted_W");
      }
      if (measured_col < 0)
        problems.push_back(path + ":" + std::to_string(line_no) + ": the header has no measured_net_power_W column (the measured net power in W)");
      continue;
    }
    const std::string where = path + ":" + std::to_string(line_no);
    if (fields.size() != header.size()) {
      problems.push_back(where + ": " + std::to_string(fields.size()) + " fields, but the header has " + std::to_string(header.size()));
      continue;
    }
    MeasuredSetup s;
    s.line = line_no;
    s.label = label_col >= 0 && !fields[static_cast<std::size_t>(label_col)].empty() ? fields[static_cast<std::size_t>(label_col)]
                                                                                     : "row " + std::to_string(setups.size() + 1);
    for (std::size_t c = 0; c < fields.size(); ++c) {
      const std::string& v = fields[c];
      const int ci = static_cast<int>(c);
      if (ci == label_col) continue;
      if (ci == measured_col) {
        if (!parse_double(v, s.measured_W) || s.measured_W <= 0)
          problems.push_back(where + ": measured_net_power_W = '" + v + "': expected a power in W greater than 0");
      } else if (ci == reference_col) {
        if (!v.empty() && !parse_double(v, s.reference_predicted_W))
          problems.push_back(where + ": reference_predicted_W = '" + v + "': expected a number in W, or an empty field");
      } else if (!v.empty()) {
        s.overrides.push_back(header[c] + "=" + v);
      }
    }
    setups.push_back(s);
  }
  if (header.empty()) problems.push_back(path + ": no header line (e.g. setup,lifters.count,measured_net_power_W)");
  else if (setups.empty() && problems.empty()) problems.push_back(path + ": no measured setups after the header");
  if (!problems.empty()) throw core::InputError(problems);
  return setups;
}

std::vector<FitParameter> parse_fit_parameters(const std::vector<std::string>& items, const MillSpec& base) {
  const std::string& base_config_path = base.path;
  std::vector<std::string> problems;
  std::vector<FitParameter> out;
  for (const std::string& item : items) {
    const auto eq = item.find('=');
    FitParameter p;
    std::stringstream keys(item.substr(0, eq));
    for (std::string k; std::getline(keys, k, '+');) p.keys.push_back(trim(k));
    bool bounds_given = false;
    if (eq != std::string::npos) {
      const std::string range = item.substr(eq + 1);
      const auto colon = range.find(':');
      if (colon == std::string::npos || !parse_double(range.substr(0, colon), p.lower) || !parse_double(range.substr(colon + 1), p.upper) ||
          !(p.lower < p.upper)) {
        problems.push_back("--fit " + item + ": bounds must be LO:HI with LO < HI, e.g. --fit materials.glass.friction=0.1:0.6");
        continue;
      }
      bounds_given = true;
    }
    const FittableField* field = nullptr;
    double base_value = std::numeric_limits<double>::quiet_NaN();
    bool ok = true;
    for (const std::string& key : p.keys) {
      const auto first = key.find('.'), last = key.rfind('.');
      const std::string name = first != last ? key.substr(first + 1, last - first - 1) : "";
      const std::string fname = last != std::string::npos ? key.substr(last + 1) : "";
      const FittableField* f = nullptr;
      for (const auto& c : fittable_fields)
        if (fname == c.field) f = &c;
      if (key.rfind("materials.", 0) != 0 || first == last || !f) {
        problems.push_back("--fit " + item + ": '" + key + "' is not a material parameter; expected materials.NAME.FIELD with FIELD one of " + fittable_list());
        ok = false;
        continue;
      }
      const auto m = base.materials.find(name);
      if (m == base.materials.end()) {
        std::string known;
        for (const auto& [n, _] : base.materials) known += (known.empty() ? "" : ", ") + n;
        problems.push_back("--fit " + item + ": " + base_config_path + " has no material '" + name + "' (it has " + known + ")");
        ok = false;
        continue;
      }
      const bool linear = base.contact.model == "linear";
      const bool linear_only = fname == "kn_N_m" || fname == "ks_N_m";
      const bool hertz_only = fname == "youngs_modulus_Pa" || fname == "shear_modulus_Pa" || fname == "poisson_ratio";
      if ((linear && hertz_only) || (!linear && linear_only)) {
        problems.push_back("--fit " + item + ": " + key + " is not used by contact.model = \"" + base.contact.model +
                           "\"; fit " + (linear ? "kn_N_m or ks_N_m" : "youngs_modulus_Pa") + " instead");
        ok = false;
      }
      if (fname == "rolling_friction" && !base.contact.rolling_friction) {
        problems.push_back("--fit " + item + ": rolling friction is off (contact.rolling_friction = false), so " + key + " has no effect");
        ok = false;
      }
      if (field && field != f) {
        problems.push_back("--fit " + item + ": keys tied with '+' must be the same kind of parameter");
        ok = false;
      }
      field = f;
      if (!std::isfinite(base_value)) base_value = material_value(m->second, fname);
    }
    if (!ok) continue;
    p.log_scale = field->log_scale;
    if (!bounds_given) {
      if (field->relative) {
        if (!(std::isfinite(base_value) && base_value > 0)) {
          problems.push_back("--fit " + item + ": the config sets no value to range around; give bounds, e.g. " + p.name() + "=LO:HI");
          continue;
        }
        p.lower = base_value * field->lower;
        p.upper = base_value * field->upper;
      } else {
        p.lower = field->lower;
        p.upper = field->upper;
      }
    }
    if (p.log_scale && p.lower <= 0) {
      problems.push_back("--fit " + item + ": " + p.name() + " is searched on a log scale; its lower bound must be > 0");
      continue;
    }
    for (const auto& q : out)
      for (const auto& k : q.keys)
        if (std::find(p.keys.begin(), p.keys.end(), k) != p.keys.end()) problems.push_back("--fit " + item + ": " + k + " is fitted twice");
    out.push_back(p);
  }
  if (!problems.empty()) throw core::InputError(problems);
  return out;
}

std::vector<std::string> setup_overrides(const CalibrationProblem& problem, std::size_t setup,
                                         const std::vector<double>& values, std::uint64_t seed) {
  std::vector<std::string> ov = problem.base_overrides;
  const auto& s = problem.setups[setup].overrides;
  ov.insert(ov.end(), s.begin(), s.end());
  for (std::size_t i = 0; i < problem.parameters.size(); ++i)
    for (const auto& k : problem.parameters[i].keys) ov.push_back(k + "=" + core::number_literal(values[i]));
  return ov;
}

SetupPrediction predict_setups(const CalibrationProblem& problem, const std::vector<double>& values, int jobs,
                               int threads_per_run, std::uint64_t seed) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t n = problem.setups.size();
  SetupPrediction p;
  p.power_W.resize(n);
  std::vector<std::string> errors(n);
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (std::size_t i; (i = next++) < n;) {
      try {
        MillSpec c = problem.load_spec(setup_overrides(problem, i, values, seed));
        c.run.seed = seed;  // all 64 bits (a --set would be limited to TOML's signed range)
        if (c.run.threads == 0) c.run.threads = threads_per_run;
        p.power_W[i] = evaluate_config(c, false).objectives.net_power_W;
      } catch (const std::exception& e) {
        errors[i] = e.what();
      }
    }
  };
  std::vector<std::thread> pool;
  for (int j = 0; j < std::max(1, std::min<int>(jobs, static_cast<int>(n))); ++j) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  for (std::size_t i = 0; i < n; ++i)
    if (!errors[i].empty())
      throw core::RunError("setup '" + problem.setups[i].label + "' (line " + std::to_string(problem.setups[i].line) + "): " + errors[i]);
  compute_loss(problem.setups, p);
  p.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return p;
}

CalibrationResult calibrate(const CalibrationProblem& problem, const CalibrationOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t d = problem.parameters.size();
  if (d == 0) throw core::InputError("calibrate: nothing to fit; give --fit materials.NAME.FIELD (or use --coefficient-only)");
  const int budget = options.budget > 0 ? options.budget : 4 + 4 * static_cast<int>(d);
  CalibrationOptions::Method method = options.method;
  if (method == CalibrationOptions::Method::automatic)
    method = budget < 10 * static_cast<int>(d) ? CalibrationOptions::Method::surrogate : CalibrationOptions::Method::direct;
  if (method == CalibrationOptions::Method::surrogate && budget < 4)
    throw core::InputError("calibrate: --budget " + std::to_string(budget) + " is too small for the surrogate fit (4 or more: 2 space-filling points, then 2 emulator steps)");
  const int jobs = std::max(1, options.jobs);

  // The search's variables: one coordinate per parameter (log10 for stiffnesses and moduli).
  std::vector<opt::Variable> variables;
  for (const auto& p : problem.parameters)
    variables.push_back({p.log_scale ? "log10(" + p.name() + ")" : p.name(), opt::Continuous{p.coordinate(p.lower), p.coordinate(p.upper)}, {}});
  opt::SearchSpec spec;
  spec.space = opt::DesignSpace(variables);
  spec.objectives = {"calibration_loss:min"};
  // The archive's definition is the search's (variables, objective); what the fit is against (base config, its
  // overrides, the setups and their measurements) is kept beside it and must match on --resume.
  const std::string definition = spec.definition();
  const std::string against = calibration_definition(problem, options.seed);
  const bool on_disk = !options.archive_path.empty() && options.archive_path != ":memory:";
  // The archive's identity: what the fit is against, and the seed (the surrogate path's run_search adds the
  // same seed under the same key, so both openings agree).
  opt::ArchiveOptions ao;
  ao.resume = options.resume;
  ao.overwrite = options.overwrite;
  ao.allow_version_change = options.allow_version_change;
  ao.objectives = spec.objectives;
  for (const auto& v : variables) ao.variables.push_back(v.name);
  ao.identity["calibration"] = nlohmann::json(against).dump();
  ao.identity["search.seed"] = std::to_string(options.seed);
  std::unique_ptr<opt::Archive> archive = std::make_unique<opt::Archive>(on_disk ? options.archive_path : ":memory:", definition, ao);
  std::vector<opt::EvaluationRecord> stored = archive->load();

  CalibrationResult result;
  int index = static_cast<int>(stored.size());
  auto record_of = [&](const std::vector<double>& values, const SetupPrediction& p, int emulator_step) {
    opt::EvaluationRecord r;
    r.design.values = coordinates_of(problem.parameters, values);
    nlohmann::json dj;
    for (std::size_t i = 0; i < d; ++i) dj[problem.parameters[i].name()] = values[i];
    r.design_json = dj.dump();
    r.means = {p.loss};
    r.stderrs = {p.loss_stderr};
    nlohmann::json extra = prediction_json(p);
    if (emulator_step >= 0) extra["emulator_step"] = emulator_step;
    r.extra_json = extra.dump();
    r.wall_s = p.wall_s;
    r.seed = options.seed;
    return r;
  };
  // Evaluations found in the archive are reused, not re-run (a resumed fit replays them).
  auto stored_prediction = [&](const std::vector<double>& coords) -> std::optional<SetupPrediction> {
    for (const auto& r : stored)
      if (r.status == opt::Status::ok && design_key(r.design.values) == design_key(coords)) {
        SetupPrediction p = prediction_from_json(r.extra_json);
        if (p.power_W.size() == problem.setups.size()) return p;
      }
    return std::nullopt;
  };
  auto evaluate_here = [&](const std::vector<double>& coords, int emulator_step) {
    if (auto p = stored_prediction(coords)) return *p;
    const std::vector<double> values = values_of(problem.parameters, coords);
    const int setup_jobs = std::min<int>(jobs, static_cast<int>(problem.setups.size()));
    SetupPrediction p = predict_setups(problem, values, setup_jobs, threads_per_job(setup_jobs), options.seed);
    opt::EvaluationRecord r = record_of(values, p, emulator_step);
    archive->append(r);
    stored.push_back(r);
    ++index;
    if (options.progress) options.progress(index, budget, values, p.loss, p.loss_stderr, p.wall_s, "");
    return p;
  };

  if (method == CalibrationOptions::Method::direct) {
    result.method = "direct (NLopt " + std::string(d >= 2 ? "BOBYQA" : "COBYLA") + " on the simulated loss)";
    std::vector<double> lower, upper, start;
    for (const auto& v : variables) {
      const auto& c = std::get<opt::Continuous>(v.domain);
      lower.push_back(c.lower);
      upper.push_back(c.upper);
      start.push_back(0.5 * (c.lower + c.upper));
    }
    const opt::LocalMinimum m = opt::minimise_bounded([&](const std::vector<double>& x) { return evaluate_here(x, -1).loss; },
                                                      lower, upper, start, budget);
    result.values = values_of(problem.parameters, m.x);
    result.prediction = evaluate_here(m.x, -1);  // stored: no new run
  } else {
    result.method = "surrogate (GP on the loss with expected improvement, then 2 steps to the loss minimum of per-setup GP power emulators; the answer is the simulated set they rank best)";
    archive.reset();  // run_search opens the archive itself
    opt::SearchOptions so;
    so.budget = budget - 2;
    so.batch_q = jobs;
    so.jobs = jobs;
    so.initial_designs = std::max(2, std::min(2 * static_cast<int>(d) + 2, budget - 3));
    so.seed = options.seed;
    so.archive_path = on_disk ? options.archive_path : ":memory:";
    so.resume = true;  // the archive opened above: created, replaced or checked there
    so.allow_version_change = options.allow_version_change;
    so.identity = {{"calibration", ao.identity["calibration"]}};
    so.executor = on_disk ? opt::ExecutorKind::processes : opt::ExecutorKind::threads;
    const int threads_each = threads_per_job(jobs);
    const CalibrationProblem prob = problem;
    const std::uint64_t seed = options.seed;
    const opt::Evaluator evaluator = [prob, threads_each, seed](const opt::Design& x, std::uint64_t) {
      // the fit's own seed, not the search's per-design one: common random numbers across parameter sets
      const SetupPrediction p = predict_setups(prob, values_of(prob.parameters, x.values), 1, threads_each, seed);
      return opt::Evaluation{{p.loss}, {p.loss_stderr}, prediction_json(p).dump()};
    };
    so.progress = [&](const opt::Progress& pr) {
      if (!pr.record || !options.progress) return;
      const auto& r = *pr.record;
      options.progress(pr.finished, budget, values_of(problem.parameters, r.design.values), r.means.empty() ? NAN : r.means[0],
                       r.stderrs.empty() ? NAN : r.stderrs[0], r.wall_s, r.status == opt::Status::ok ? "" : r.error);
    };
    std::vector<opt::EvaluationRecord> searched;
    if (!on_disk) {
      // an in-memory archive lives only as long as one Archive object: hand the search's records over directly
      searched = opt::run_search(spec, evaluator, so).evaluations;
    } else {
      opt::run_search(spec, evaluator, so);
    }
    archive = std::make_unique<opt::Archive>(on_disk ? options.archive_path : ":memory:", definition, true);
    stored = on_disk ? archive->load() : searched;
    if (!on_disk)
      for (auto r : stored) archive->append(r);
    index = static_cast<int>(stored.size());

    // Then two emulator steps: the loss minimum of per-setup power emulators, simulated, and again with that run
    // included. The last of them is the answer (simulated, so its table is real DEM output).
    // Step k learns from the search's records and the steps before it only, so a resumed fit replays the same
    // steps from the archive instead of simulating new ones.
    std::vector<double> coords;
    for (int step = 0; step < 2; ++step) {
      std::vector<opt::EvaluationRecord> training;
      for (const auto& r : stored) {
        const auto j = nlohmann::json::parse(r.extra_json.empty() ? "{}" : r.extra_json, nullptr, false);
        if (!j.is_object() || j.value("emulator_step", -1) < step) training.push_back(r);
      }
      coords = emulated_optimum(problem, variables, training, options.seed);
      evaluate_here(coords, step);
    }
    // The answer: of every simulated set, the one the emulators (trained on all of them) put lowest. The last step
    // usually, but a noisy last run must not hide a better set already simulated, nor a lucky one win by noise.
    const PowerEmulators all = fit_emulators(problem, variables, stored, options.seed);
    std::size_t pick = 0;
    for (std::size_t i = 1; i < all.unit.size(); ++i)
      if (all.loss(all.unit[i]) < all.loss(all.unit[pick])) pick = i;
    coords = from_unit(variables, all.unit[pick]);
    result.values = values_of(problem.parameters, coords);
    result.prediction = all.simulated[pick];
    result.emulated_loss = all.loss(all.unit[pick]);
  }
  double best = std::numeric_limits<double>::infinity();
  for (const auto& r : stored)
    if (r.status == opt::Status::ok && !r.means.empty() && r.means[0] < best) {
      best = r.means[0];
      result.best_evaluated_values = values_of(problem.parameters, r.design.values);
    }
  if (result.best_evaluated_values.empty()) throw core::RunError("calibrate: no parameter set gave a finite loss; see the errors above");
  result.best_evaluated_loss = best;
  result.evaluations = static_cast<int>(stored.size());
  result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace liftopt::study
