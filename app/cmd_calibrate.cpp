#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "study/calibration.hpp"
#include "app/commands.hpp"
#include "app/config.hpp"
#include "study/read_spec.hpp"
#include "study/evaluation.hpp"
#include "core/files.hpp"
#include "core/text.hpp"
#include "core/error.hpp"
#include "optimizer/mpi_executor.hpp"

namespace liftopt::app {
namespace {

namespace opt = liftopt::optimizer;

std::string percent(double fraction) { return core::format_number(100 * fraction, 3) + " %"; }

/// Seed 000 Figure 3: measured = k x predicted through the origin, with every setup and without the one of largest
/// residual. Returns the text and fills `j`.
std::string regression_report(const std::string& title, const std::vector<double>& predicted,
                              const std::vector<study::MeasuredSetup>& setups, nlohmann::json& j) {
  std::vector<double> measured;
  for (const auto& s : setups) measured.push_back(s.measured_W);
  const opt::ProportionalFit all = opt::fit_proportional(predicted, measured);
  auto line = [](const opt::ProportionalFit& f) {
    return "k = " + core::format_estimate(f.coefficient, f.coefficient_stderr, 3) + ", R² = " + core::format_number(f.r_squared, 3) +
           " (centred; " + core::format_number(f.r_squared_uncentred, 3) + " uncentred, " + core::format_number(f.r_squared_reverse, 3) +
           " for predicted on measured), r² = " + core::format_number(f.pearson_r_squared, 3);
  };
  auto to_json = [](const opt::ProportionalFit& f) {
    return nlohmann::json{{"points", f.points},
                          {"coefficient", f.coefficient},
                          {"coefficient_stderr", f.coefficient_stderr},
                          {"r_squared", f.r_squared},
                          {"r_squared_uncentred", f.r_squared_uncentred},
                          {"r_squared_reverse", f.r_squared_reverse},
                          {"pearson_r_squared", f.pearson_r_squared},
                          {"residuals_W", f.residuals}};
  };
  std::ostringstream os;
  os << title << "\n    all " << all.points << " setups:   " << line(all) << "\n";
  j = to_json(all);
  if (all.points >= 3) {
    const opt::ProportionalFit without = opt::fit_proportional_without(predicted, measured, all.worst);
    os << "    without '" << setups[all.worst].label << "' (largest residual, "
       << core::format_number(all.residuals[all.worst], 3) << " W): " << line(without) << "\n";
    j["without_worst"] = to_json(without);
    j["without_worst"]["left_out"] = setups[all.worst].label;
  }
  return os.str();
}

/// The per-setup table: measured, predicted ± se, difference and relative error.
std::string setup_table(const std::vector<study::MeasuredSetup>& setups, const study::SetupPrediction& p, bool with_reference) {
  std::size_t w0 = 8;
  for (const auto& s : setups) w0 = std::max(w0, s.label.size() + 2);
  std::ostringstream os;
  os << std::left << "    " << std::setw(static_cast<int>(w0)) << "setup" << std::setw(14) << "measured [W]" << std::setw(20)
     << "predicted [W]" << std::setw(26) << "predicted - measured [W]" << std::setw(16) << "relative error";
  if (with_reference) os << "reference [W]";
  os << "\n";
  for (std::size_t i = 0; i < setups.size(); ++i) {
    const double diff = p.power_W[i].mean - setups[i].measured_W;
    os << "    " << std::setw(static_cast<int>(w0)) << setups[i].label << std::setw(14) << core::format_number(setups[i].measured_W, 4)
       << std::setw(20) << core::format_estimate(p.power_W[i].mean, p.power_W[i].stderr_, 4) << std::setw(26) << core::format_number(diff, 3)
       << std::setw(16) << percent(diff / setups[i].measured_W);
    if (with_reference) os << core::format_number(setups[i].reference_predicted_W, 4);
    os << "\n";
  }
  os << "    loss (mean squared relative error) " << core::format_estimate(p.loss, p.loss_stderr, 3) << ", rms relative error "
     << percent(std::sqrt(p.loss)) << "\n";
  return os.str();
}

/// A CSV field in double quotes, inner quotes doubled.
std::string quoted(const std::string& field) {
  std::string q = "\"";
  for (char c : field) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string setups_csv(const std::vector<study::MeasuredSetup>& setups, const study::SetupPrediction& p) {
  std::ostringstream csv;
  csv << "setup,overrides,measured_net_power_W,predicted_net_power_W,predicted_stderr_W,relative_error,reference_predicted_W\n";
  for (std::size_t i = 0; i < setups.size(); ++i) {
    std::string ov;
    for (const auto& o : setups[i].overrides) ov += (ov.empty() ? "" : " ") + o;
    csv << quoted(setups[i].label) << ',' << quoted(ov) << ',' << core::format_full(setups[i].measured_W) << ','
        << core::format_full(p.power_W[i].mean) << ',';
    // an unknown standard error (one batch) is an empty field, as in sweep's CSV, not "nan" or 0
    if (std::isfinite(p.power_W[i].stderr_)) csv << core::format_full(p.power_W[i].stderr_);
    csv << ','
        << core::format_full((p.power_W[i].mean - setups[i].measured_W) / setups[i].measured_W) << ',';
    if (std::isfinite(setups[i].reference_predicted_W)) csv << core::format_full(setups[i].reference_predicted_W);
    csv << "\n";
  }
  return csv.str();
}

/// The largest --measured file read: a table of measured setups is a few kB; 64 MiB is far beyond any real one
/// and keeps a wrong path (a disk image, /dev/zero) from being read for minutes.
constexpr std::uintmax_t kMaxMeasuredBytes = 64ull << 20;

/// --measured must be a regular UTF-8 file under kMaxMeasuredBytes: its labels and keys go into the JSON and
/// the archive, which hold UTF-8 only (a stray Latin-1 byte failed them after every DEM run).
void check_measured_file(const std::string& path) {
  namespace fs = std::filesystem;
  const std::string head = "--measured " + core::printable(path) + ": ";
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (!fs::exists(st)) throw core::InputError(head + "no such file");
  if (!fs::is_regular_file(st))
    throw core::InputError(head + "not a regular file (allowed: a CSV file of at most 64 MiB)");
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec || size > kMaxMeasuredBytes)
    throw core::InputError(head + (ec ? "cannot read its size" : core::format_number(static_cast<double>(size) / (1 << 20), 3) + " MiB") +
                           " (allowed: a CSV file of at most 64 MiB)");
  std::ifstream in(path, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!in.good() && !in.eof()) throw core::InputError(head + "cannot read the file");
  if (const std::size_t bad = core::invalid_utf8_at(text); bad != std::string::npos) {
    const std::size_t line_start = text.rfind('\n', bad == 0 ? 0 : bad - 1);
    const std::size_t column = bad - (line_start == std::string::npos || bad == 0 ? 0 : line_start + 1) + 1;
    const auto line = 1 + std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(bad), '\n');
    throw core::InputError(core::printable(path) + ":" + std::to_string(line) + ":" + std::to_string(column) + ": byte " +
                           core::printable(text.substr(bad, 1)) + " is not UTF-8 (allowed: UTF-8 text; save the CSV as UTF-8)");
  }
}

study::CalibrationOptions study_options(const CalibrateOptions& o) {
  study::CalibrationOptions co;
  co.budget = o.budget;
  co.jobs = o.jobs;
  co.seed = o.seed;
  co.method = o.method == "surrogate" ? study::CalibrationOptions::Method::surrogate
              : o.method == "direct"  ? study::CalibrationOptions::Method::direct
                                      : study::CalibrationOptions::Method::automatic;
  return co;
}

}  // namespace

void check_calibrate_on_mpi(const CalibrateOptions& o) {
  if (o.coefficient_only)
    throw core::InputError("calibrate --coefficient-only --executor mpi: not available (one parameter set, its setups run in threads of one process); use --executor processes --jobs N");
  // every --fit item is one parameter ("a+b" ties two keys to one value)
  if (study::calibration_method(o.fit.size(), study_options(o)) != study::CalibrationOptions::Method::direct) return;
  throw core::InputError(
      "calibrate --executor mpi: " +
      (o.method == "direct" ? std::string("--method direct")
                            : "--budget " + std::to_string(o.budget > 0 ? o.budget : 4 + 4 * static_cast<int>(o.fit.size())) +
                                  " (10 or more parameter sets per fitted parameter) picks the direct method, which") +
      " is not available on MPI ranks (NLopt asks for one parameter set at a time, so the other ranks would idle); use --method surrogate, or --executor processes");
}

int run_calibrate(const CalibrateOptions& o) {
  study::CalibrationProblem problem;
  problem.config_path = o.config;
  problem.base_overrides = o.overrides;
  problem.base = load_config_source(o.config, o.overrides);  // the file is read once; every setup is typed values on it
  problem.measured_path = o.measured_path;
  check_measured_file(o.measured_path);
  problem.setups = study::read_measured_csv(o.measured_path);
  if (!o.coefficient_only && o.fit.empty())
    throw core::InputError("calibrate: say what to fit (--fit materials.NAME.FIELD[=LO:HI], repeatable) or give --coefficient-only");
  if (o.coefficient_only && !o.fit.empty())
    throw core::InputError("calibrate: --coefficient-only simulates the setups as configured; it cannot be combined with --fit");
  if (!o.coefficient_only) problem.parameters = study::parse_fit_parameters(o.fit, study::read_spec(problem.base));
  core::check_output_path("--json", o.json_path, {".json"});
  core::check_output_path("--csv", o.csv_path, {".csv"});
  const std::string archive_path =
      o.archive_path.empty() ? std::filesystem::path(o.config).stem().string() + ".calibrate.db" : o.archive_path;
  if (!o.coefficient_only) core::check_output_path("--archive", archive_path, {});  // a fit stores every set there

  // Every setup must load and have a valid layout before any DEM time is spent (at the config's parameter values),
  // and load at both ends of every fitted range (a range the config refuses would fail only mid-fit). A column
  // that the fit or --seed sets would be silently overridden: refuse it.
  std::vector<std::string> problems;
  std::vector<double> lower, upper;
  for (const auto& p : problem.parameters) lower.push_back(p.lower), upper.push_back(p.upper);
  for (std::size_t i = 0; i < problem.setups.size(); ++i) {
    const auto& s = problem.setups[i];
    const std::string where = o.measured_path + ":" + std::to_string(s.line) + ": setup '" + s.label + "': ";
    for (const auto& ov : s.overrides) {
      const std::string key = ov.substr(0, ov.find('='));
      if (key == "run.seed") problems.push_back(where + "column run.seed: the fit sets every run's seed (use --seed)");
      for (const auto& p : problem.parameters)
        if (std::find(p.keys.begin(), p.keys.end(), key) != p.keys.end())
          problems.push_back(where + "column " + key + " is fitted (--fit " + p.name() + "); drop the column or the --fit");
    }
    try {
      const study::MillSpec c = study::setup_spec(problem, i, {});
      const auto layout = study::layout_problems(c);
      for (const auto& p : layout) problems.push_back(where + p);
      if (layout.empty()) study::check_run_plan(c);  // run length and time step
      study::check_stop_targets_reachable(c);
    } catch (const core::InputError& e) {
      for (const auto& p : e.problems()) problems.push_back(where + p);
    }
    for (const auto* bound : {&lower, &upper}) {
      if (problem.parameters.empty()) break;
      try {
        study::setup_spec(problem, i, *bound);
      } catch (const core::InputError& e) {
        for (const auto& p : e.problems())
          problems.push_back(where + "at the " + (bound == &lower ? "lower" : "upper") + " end of the --fit ranges: " + p);
      }
    }
  }
  if (!problems.empty()) throw core::InputError(problems);
  const bool with_reference = std::all_of(problem.setups.begin(), problem.setups.end(),
                                          [](const study::MeasuredSetup& s) { return std::isfinite(s.reference_predicted_W); });

  // Under MPI every rank has read and checked the same input above; ranks 1..K-1 then only simulate the
  // parameter sets rank 0 sends (never opening the archive), and rank 0 fits, writes and prints.
  const bool on_mpi = o.executor == "mpi";
  study::CalibrationOptions co = study_options(o);
  if (on_mpi && !o.coefficient_only) {  // check_calibrate_on_mpi refused the rest before MPI started
    if (opt::mpi::rank() > 0) return opt::mpi::serve(study::calibration_evaluator(problem, co));
    co.make_executor = [](const opt::Evaluator&) { return opt::mpi::make_executor(); };
  }

  std::cout << "liftopt calibrate " << o.config << ": " << problem.setups.size() << " measured setups from " << o.measured_path << "\n";
  nlohmann::json out = {{"config", o.config}, {"measured", o.measured_path}};
  study::SetupPrediction prediction;
  if (o.coefficient_only) {
    const int jobs = std::max(1, std::min<int>(o.jobs, static_cast<int>(problem.setups.size())));
    std::cout << "  simulating every setup at the config's parameter values, " << jobs << " at a time\n" << std::flush;
    prediction = study::predict_setups(problem, {}, jobs, study::threads_per_job(jobs), o.seed);
    std::cout << "  " << core::format_number(prediction.wall_s, 3) << " s\n";
  } else {
    co.archive_path = archive_path;
    co.resume = o.resume;
    co.overwrite = o.overwrite;
    co.allow_version_change = o.allow_version_change;
    study::check_calibration_options(problem.parameters.size(), co);  // before the head names an archive
    const auto& params = problem.parameters;
    for (const auto& p : params)
      std::cout << "  fitting " << p.name() << " in [" << core::format_number(p.lower, 4) << ", " << core::format_number(p.upper, 4) << "]"
                << (p.log_scale ? " (log scale)" : "") << "\n";
    std::cout << "  budget " << (co.budget > 0 ? co.budget : 4 + 4 * static_cast<int>(params.size())) << " parameter sets x "
              << core::counted(static_cast<long long>(problem.setups.size()), "DEM run", "DEM runs") << (on_mpi ? " (one set per MPI worker rank)" : "") << ", archive " << co.archive_path << (!std::filesystem::exists(co.archive_path) ? " (new)" : o.resume ? " (resumed)" : o.overwrite ? " (replaced)" : "") << "\n"
              << std::flush;
    co.progress = [&](int index, int budget, const std::vector<double>& v, double loss, double se, double wall_s,
                      const std::string& error) {
      std::ostringstream line;
      line << "  [" << index << "/" << budget << "]";
      for (std::size_t i = 0; i < params.size(); ++i) line << " " << params[i].name() << "=" << core::format_number(v[i], 4);
      if (!error.empty()) {
        line << " -> failed: " << error;
      } else {
        line << " -> loss " << core::format_estimate(loss, se, 3) << " (rms relative error " << percent(std::sqrt(std::max(0.0, loss)))
             << "), " << core::format_number(wall_s, 3) << " s";
      }
      std::cout << line.str() << std::endl;
    };
    const study::CalibrationResult r = study::calibrate(problem, co);
    prediction = r.prediction;
    std::cout << "  method: " << r.method << "\n  " << r.evaluations << " parameter sets simulated, "
              << core::format_duration(r.wall_s) << "\n\nfitted values\n";
    nlohmann::json fitted = nlohmann::json::array();
    for (std::size_t i = 0; i < params.size(); ++i) {
      std::cout << "    " << params[i].name() << " = " << core::format_number(r.values[i], 5) << "   (best simulated set: "
                << core::format_number(r.best_evaluated_values[i], 5) << ")\n";
      fitted.push_back({{"keys", params[i].keys}, {"value", r.values[i]}, {"lower", params[i].lower}, {"upper", params[i].upper},
                        {"log_scale", params[i].log_scale}, {"best_evaluated_value", r.best_evaluated_values[i]}});
    }
    std::cout << "    best simulated loss " << core::format_number(r.best_evaluated_loss, 3);
    if (std::isfinite(r.emulated_loss)) std::cout << "; the emulators' loss at the answer " << core::format_number(r.emulated_loss, 3);
    std::cout << "\n";
    out["fitted"] = fitted;
    out["method"] = r.method;
    out["evaluations"] = r.evaluations;
    out["wall_s"] = r.wall_s;
  }

  // Runs of under two whole measured revolutions have no standard errors (study/evaluation.cpp says so for one
  // run): the heading claims ± only where some setup has one, as sweep's does.
  const bool any_stderr =
      std::any_of(prediction.power_W.begin(), prediction.power_W.end(), [](const auto& e) { return std::isfinite(e.stderr_); });
  std::cout << "\nsetups" << (o.coefficient_only ? " at the config's values" : " at the fitted values")
            << (any_stderr ? std::string(" (± one standard error over revolutions)") : " (" + std::string(study::no_standard_errors) + ")") << "\n"
            << setup_table(problem.setups, prediction, with_reference);
  std::vector<double> predicted;
  for (const auto& e : prediction.power_W) predicted.push_back(e.mean);
  nlohmann::json reg;
  std::cout << "\n" << regression_report("calibration coefficient, measured = k x predicted (through the origin, seed 000 Fig. 3)",
                                           predicted, problem.setups, reg);
  out["regression"] = reg;
  if (with_reference) {
    std::vector<double> ref;
    for (const auto& s : problem.setups) ref.push_back(s.reference_predicted_W);
    nlohmann::json rj;
    std::cout << regression_report("  the same regression on the file's reference_predicted_W", ref, problem.setups, rj);
    out["reference_regression"] = rj;
  }
  out["loss"] = prediction.loss;
  out["loss_stderr"] = prediction.loss_stderr;
  for (std::size_t i = 0; i < problem.setups.size(); ++i)
    out["setups"].push_back({{"setup", problem.setups[i].label},
                             {"overrides", problem.setups[i].overrides},
                             {"measured_net_power_W", problem.setups[i].measured_W},
                             {"predicted_net_power_W", prediction.power_W[i].mean},
                             {"predicted_stderr_W", prediction.power_W[i].stderr_}});
  if (!o.json_path.empty()) core::write_file_atomically(o.json_path, out.dump(2) + "\n");
  if (!o.csv_path.empty()) core::write_file_atomically(o.csv_path, setups_csv(problem.setups, prediction));
  return 0;
}

}  // namespace liftopt::app
