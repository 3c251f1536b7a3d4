#include "study/calibration.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "core/error.hpp"
#include "core/text.hpp"
#include "optimizer/archive.hpp"
#include "optimizer/local_minimise.hpp"
#include "optimizer/search.hpp"
#include "study/calibration/detail.hpp"
#include "study/mill_case.hpp"

namespace liftopt::study {

using namespace calibration_detail;

namespace {

std::string design_key(const std::vector<double>& values) {
  std::string k;
  for (double v : values) k += core::number_literal(v) + ";";
  return k;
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

/// An executor used through another's: the fit's one executor serves the search (which destroys what its
/// make_executor gives it) and then the emulator steps.
class Borrowed final : public opt::Executor {
 public:
  explicit Borrowed(opt::Executor& e) : e_(e) {}
  std::size_t capacity() const override { return e_.capacity(); }
  std::size_t running() const override { return e_.running(); }
  void submit(opt::Job job) override { e_.submit(std::move(job)); }
  opt::JobResult wait() override { return e_.wait(); }

 private:
  opt::Executor& e_;
};

int budget_of(std::size_t parameters, const CalibrationOptions& options) {
  return options.budget > 0 ? options.budget : 4 + 4 * static_cast<int>(parameters);
}

}  // namespace

CalibrationOptions::Method calibration_method(std::size_t parameters, const CalibrationOptions& options) {
  if (options.method != CalibrationOptions::Method::automatic) return options.method;
  return budget_of(parameters, options) < 10 * static_cast<int>(parameters) ? CalibrationOptions::Method::surrogate
                                                                            : CalibrationOptions::Method::direct;
}

opt::Evaluator calibration_evaluator(const CalibrationProblem& problem, const CalibrationOptions& options) {
  const int threads_each = threads_per_job(std::max(1, options.jobs));
  const std::uint64_t seed = options.seed;
  return [problem, threads_each, seed](const opt::Design& x, std::uint64_t) {
    // the fit's own seed, not the search's per-design one: common random numbers across parameter sets
    const SetupPrediction p = predict_setups(problem, values_of(problem.parameters, x.values), 1, threads_each, seed);
    return opt::Evaluation{{p.loss}, {p.loss_stderr}, prediction_json(p).dump()};
  };
}

void check_calibration_options(std::size_t d, const CalibrationOptions& options) {
  if (d == 0) throw core::InputError("calibrate: nothing to fit; give --fit materials.NAME.FIELD (or use --coefficient-only)");
  const int budget = budget_of(d, options);
  const CalibrationOptions::Method method = calibration_method(d, options);
  if (method == CalibrationOptions::Method::direct && options.make_executor)
    throw core::InputError("calibrate --method direct: not available on an executor such as --executor mpi (NLopt asks for one parameter set at a time, so the other workers would idle); use --method surrogate, or --executor processes");
  if (method == CalibrationOptions::Method::surrogate && budget < 4)
    throw core::InputError("calibrate: --budget " + std::to_string(budget) + ": too small for the surrogate fit (got " + std::to_string(budget) +
                           "; allowed: 4 or more, 2 space-filling points and then 2 emulator steps)");
}

CalibrationResult calibrate(const CalibrationProblem& problem, const CalibrationOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t d = problem.parameters.size();
  check_calibration_options(d, options);
  const int budget = budget_of(d, options);
  const CalibrationOptions::Method method = calibration_method(d, options);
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
    const opt::Evaluator evaluator = calibration_evaluator(problem, options);
    // One executor for the whole fit (the archive is open by now, so a refused archive never started one).
    std::unique_ptr<opt::Executor> executor;
    if (options.make_executor) {
      executor = options.make_executor(evaluator);
      if (!executor || executor->capacity() == 0) throw core::RunError("calibrate: the executor has no worker to evaluate on");
      so.jobs = so.batch_q = static_cast<int>(executor->capacity());
      so.make_executor = [&executor](const opt::LevelEvaluator&, std::size_t) { return std::make_unique<Borrowed>(*executor); };
    }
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
    // With an executor (MPI ranks) a step is one job there, like the search's: the ranks are where the DEM time
    // is meant to go, a crash there is a failed evaluation, not a dead fit, and a step is one set in any case
    // (step 1 needs step 0's result). A failed step is stored as failed and the next step learns without it.
    auto evaluate_remotely = [&](const std::vector<double>& coords, int emulator_step) {
      if (stored_prediction(coords)) return;
      const std::vector<double> values = values_of(problem.parameters, coords);
      executor->submit(opt::Job{1, opt::Design{coords}, options.seed});
      const opt::JobResult res = executor->wait();
      opt::EvaluationRecord r;
      if (res.ok) {
        SetupPrediction p = prediction_from_json(res.evaluation.extra_json);
        r = record_of(values, p, emulator_step);
      } else {
        r = record_of(values, SetupPrediction{}, emulator_step);
        r.status = opt::Status::failed;
        r.means.clear();
        r.stderrs.clear();
        r.error = res.error;
        r.extra_json = nlohmann::json{{"emulator_step", emulator_step}}.dump();
        r.wall_s = res.wall_s;
      }
      archive->append(r);
      stored.push_back(r);
      ++index;
      if (options.progress)
        options.progress(index, budget, values, res.ok ? r.means[0] : NAN, res.ok ? r.stderrs[0] : NAN, r.wall_s, res.ok ? "" : res.error);
    };
    // The emulators learn from the records in design order, not the order they finished in (which two workers do
    // not fix): the same simulated sets give the same steps however they were run.
    const auto by_design = [](std::vector<opt::EvaluationRecord> records) {
      std::stable_sort(records.begin(), records.end(),
                       [](const opt::EvaluationRecord& a, const opt::EvaluationRecord& b) { return a.design.values < b.design.values; });
      return records;
    };
    std::vector<double> coords;
    for (int step = 0; step < 2; ++step) {
      std::vector<opt::EvaluationRecord> training;
      for (const auto& r : stored) {
        const auto j = nlohmann::json::parse(r.extra_json.empty() ? "{}" : r.extra_json, nullptr, false);
        if (!j.is_object() || j.value("emulator_step", -1) < step) training.push_back(r);
      }
      coords = emulated_optimum(problem, variables, by_design(training), options.seed);
      if (executor)
        evaluate_remotely(coords, step);
      else
        evaluate_here(coords, step);
    }
    executor.reset();  // releases the workers (MPI ranks) before the last fit, which runs on this process alone
    // The answer: of every simulated set, the one the emulators (trained on all of them) put lowest. The last step
    // usually, but a noisy last run must not hide a better set already simulated, nor a lucky one win by noise.
    const PowerEmulators all = fit_emulators(problem, variables, by_design(stored), options.seed);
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
