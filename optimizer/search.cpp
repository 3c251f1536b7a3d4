#include "optimizer/search.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <map>
#include <span>
#include <stdexcept>
#include <unordered_set>

#include "core/error.hpp"
#include "core/text.hpp"
#include "optimizer/acquisition.hpp"
#include "optimizer/multifidelity_acquisition.hpp"
#include "optimizer/nlopt_minimise.hpp"

namespace liftopt::optimizer {
namespace {

using Clock = std::chrono::steady_clock;

// The ok evaluations as GP training data.
struct TrainingData {
  std::vector<Design> designs;
  Eigen::MatrixXd x;    // n x D encoded
  Eigen::MatrixXd y;    // n x m
  Eigen::MatrixXd se2;  // n x m
  bool noisy = false;
};

TrainingData collect(const SearchSpec& spec, const std::vector<EvaluationRecord>& finished) {
  TrainingData t;
  const auto m = spec.objectives.size();
  std::vector<const EvaluationRecord*> ok;
  for (const auto& r : finished)
    if (r.status == Status::ok && r.means.size() == m) ok.push_back(&r);
  const auto n = static_cast<Eigen::Index>(ok.size());
  t.x.resize(n, spec.space.encoded_size());
  t.y.resize(n, static_cast<Eigen::Index>(m));
  t.se2 = Eigen::MatrixXd::Zero(n, static_cast<Eigen::Index>(m));
  for (Eigen::Index i = 0; i < n; ++i) {
    t.designs.push_back(ok[i]->design);
    t.x.row(i) = spec.space.encode(ok[i]->design).transpose();
    for (std::size_t k = 0; k < m; ++k) {
      t.y(i, k) = ok[i]->means[k];
      // an unknown standard error (NaN: an outside simulation gave none) adds no known noise; the GP's own
      // fitted noise term still covers it
      const double se = k < ok[i]->stderrs.size() && std::isfinite(ok[i]->stderrs[k]) ? ok[i]->stderrs[k] : 0.0;
      t.se2(i, k) = se * se;
      if (se > 0) t.noisy = true;
    }
  }
  return t;
}

std::vector<GaussianProcess> fit_models(const TrainingData& t, const SearchOptions& o, ProposalState& state) {
  const auto m = static_cast<std::size_t>(t.y.cols());
  state.hyper.resize(m);
  std::vector<GaussianProcess> models;
  for (std::size_t k = 0; k < m; ++k) {
    GpFitOptions g = o.gp;
    g.seed = state.rng();
    models.push_back(GaussianProcess::fit(t.x, t.y.col(static_cast<Eigen::Index>(k)),
                                          t.se2.col(static_cast<Eigen::Index>(k)), g, state.hyper[k]));
    state.hyper[k] = models.back().hyperparameters();
  }
  return models;
}

// Acquisition over encoded inputs: a batched form for the candidate pool and a single-point form for polishing.
struct Acquisition {
  std::function<void(const Eigen::MatrixXd&, Eigen::VectorXd&)> batch;
  std::function<double(const Eigen::VectorXd&)> single;
};

Acquisition make_ehvi(const std::vector<GaussianProcess>& models, const BoxDecomposition& boxes) {
  Acquisition a;
  a.batch = [&models, &boxes](const Eigen::MatrixXd& xs, Eigen::VectorXd& out) {
    const auto m = models.size();
    std::vector<Eigen::VectorXd> mean(m), var(m);
    for (std::size_t k = 0; k < m; ++k) models[k].predict(xs, mean[k], var[k]);
    out.resize(xs.rows());
    std::vector<double> mu(m), sd(m);
    for (Eigen::Index i = 0; i < xs.rows(); ++i) {
      for (std::size_t k = 0; k < m; ++k) {
        mu[k] = mean[k][i];
        sd[k] = std::sqrt(var[k][i]);
      }
      out[i] = expected_hypervolume_improvement(boxes, mu, sd);
    }
  };
  a.single = [&models, &boxes](const Eigen::VectorXd& x) {
    const auto m = models.size();
    std::vector<double> mu(m), sd(m);
    for (std::size_t k = 0; k < m; ++k) {
      const auto p = models[k].predict(x);
      mu[k] = p.mean;
      sd[k] = std::sqrt(p.variance);
    }
    return expected_hypervolume_improvement(boxes, mu, sd);
  };
  return a;
}

Acquisition make_ei(const GaussianProcess& model, double best) {
  Acquisition a;
  a.batch = [&model, best](const Eigen::MatrixXd& xs, Eigen::VectorXd& out) {
    Eigen::VectorXd mean, var;
    model.predict(xs, mean, var);
    out.resize(xs.rows());
    for (Eigen::Index i = 0; i < xs.rows(); ++i) out[i] = expected_improvement(best, mean[i], std::sqrt(var[i]));
  };
  a.single = [&model, best](const Eigen::VectorXd& x) {
    const auto p = model.predict(x);
    return expected_improvement(best, p.mean, std::sqrt(p.variance));
  };
  return a;
}

// Moves the active continuous variables of `d` to a local maximum of the acquisition (BOBYQA, Powell 2009).
Design polish(const DesignSpace& space, const Acquisition& acq, const Design& d, int evaluations) {
  std::vector<std::size_t> vars;
  const auto on = space.active(d);
  for (auto i : space.continuous_indices())
    if (on[i]) vars.push_back(i);
  const auto n = vars.size();
  if (n == 0 || evaluations <= 0) return d;
  // The design with its polished variables at z (each scaled to [0, 1] over its range).
  auto at = [&](std::span<const double> z) {
    Design out = d;
    for (std::size_t i = 0; i < n; ++i) {
      const auto& c = std::get<Continuous>(space.variables()[vars[i]].domain);
      out.values[vars[i]] = c.lower + std::clamp(z[i], 0.0, 1.0) * (c.upper - c.lower);
    }
    return space.canonical(std::move(out));
  };
  const auto objective = [&](std::span<const double> z, std::span<double>) {
    // A point the constraint or the acquisition cannot score ranks below every other (each acquisition value
    // here is >= 0), as an invalid one does: polishing refines a candidate, it is no reason to stop the search.
    try {
      const Design p = at(z);
      if (!space.invalid_reason(p).empty()) return -1.0;
      const double v = acq.single(space.encode(p));
      return std::isfinite(v) ? v : -1.0;
    } catch (...) {
      return -1.0;
    }
  };
  std::vector<double> z(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto& c = std::get<Continuous>(space.variables()[vars[i]].domain);
    z[i] = (d.values[vars[i]] - c.lower) / (c.upper - c.lower);
  }
  NloptSettings s;
  s.algorithm = n >= 2 ? NloptAlgorithm::bobyqa : NloptAlgorithm::cobyla;
  s.maximise = true;
  s.lower.assign(n, 0.0);
  s.upper.assign(n, 1.0);
  s.max_evaluations = evaluations;
  s.xtol_rel = 1e-6;
  s.initial_step.assign(n, 0.05);
  // NLopt's end point, also after a roundoff-limited stop (its best point found); after a failure it is still
  // a design, and the caller scores it against the unpolished candidate.
  const NloptResult r = optimise_with_nlopt(objective, s, std::move(z));
  return at(r.x);
}

// Maximises `acq` over new valid designs: candidate pool, then polish of the best few.
std::optional<Design> maximise(const SearchSpec& spec, const Acquisition& acq, const std::vector<Design>& bases,
                               const DesignSet& seen, const AcquisitionOptions& o, std::mt19937_64& rng) {
  const auto& space = spec.space;
  std::vector<Design> pool;
  DesignSet in_pool(space);
  auto add = [&](Design d) {
    if (!seen.contains(d) && in_pool.insert(d)) pool.push_back(std::move(d));
  };
  for (int i = 0; i < o.random_candidates; ++i) add(space.random(rng));
  static constexpr double scales[] = {0.01, 0.03, 0.1, 0.3};
  std::uniform_int_distribution<std::size_t> pick(0, bases.empty() ? 0 : bases.size() - 1);
  for (int i = 0; i < o.perturbed_candidates && !bases.empty(); ++i)
    add(space.perturb(bases[pick(rng)], scales[i % 4], rng));
  if (pool.empty()) return std::nullopt;
  Eigen::MatrixXd x(static_cast<Eigen::Index>(pool.size()), space.encoded_size());
  for (std::size_t i = 0; i < pool.size(); ++i) x.row(static_cast<Eigen::Index>(i)) = space.encode(pool[i]).transpose();
  Eigen::VectorXd value;
  acq.batch(x, value);
  std::vector<std::size_t> order(pool.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return value[a] > value[b]; });

  std::optional<Design> best;
  double best_value = -std::numeric_limits<double>::infinity();
  int polished = 0;
  for (std::size_t r = 0; r < order.size() && polished < std::max(o.polish_starts, 1); ++r) {
    const Design& c = pool[order[r]];
    if (!space.invalid_reason(c).empty()) continue;  // the constraint is only asked of promising candidates
    ++polished;
    if (value[order[r]] > best_value) {
      best_value = value[order[r]];
      best = c;
    }
    Design p = polish(space, acq, c, o.polish_evaluations);
    if (seen.contains(p) || !space.invalid_reason(p).empty()) continue;
    const double v = acq.single(space.encode(p));
    if (v > best_value) {
      best_value = v;
      best = std::move(p);
    }
  }
  return best;
}

std::vector<double> scaled(const std::vector<double>& f, const std::vector<double>& lo, const std::vector<double>& hi) {
  std::vector<double> s(f.size());
  for (std::size_t k = 0; k < f.size(); ++k) s[k] = (f[k] - lo[k]) / std::max(hi[k] - lo[k], 1e-12);
  return s;
}

}  // namespace

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

std::uint64_t evaluation_seed(std::uint64_t search_seed, std::uint64_t submission) {
  return splitmix64(search_seed * 0x100000001B3ull + submission);
}

int initial_design_count(const DesignSpace& space, const SearchOptions& options) {
  return options.initial_designs > 0 ? options.initial_designs : std::max<int>(6, 2 * (static_cast<int>(space.size()) + 1));
}

int initial_high_design_count(const DesignSpace& space, const SearchOptions& options) {
  const int n = initial_design_count(space, options);
  return std::min(n, options.initial_high_designs > 0 ? options.initial_high_designs : std::max(3, (n + 2) / 3));
}

int level_index(const std::vector<std::string>& levels, const EvaluationRecord& r) {
  if (levels.size() < 2) return 0;
  if (r.level.empty()) return -1;
  const auto it = std::find(levels.begin(), levels.end(), r.level);
  return it == levels.end() ? -1 : static_cast<int>(it - levels.begin());
}

std::vector<double> level_cpu_seconds(const std::vector<EvaluationRecord>& records, const std::vector<std::string>& levels) {
  std::vector<double> cpu(std::max<std::size_t>(levels.size(), 1), 0.0);
  for (const auto& r : records) {
    const int l = level_index(levels, r);
    if (r.status != Status::invalid && l >= 0) cpu[static_cast<std::size_t>(l)] += r.wall_s;
  }
  return cpu;
}

std::vector<double> measured_level_costs(const std::vector<EvaluationRecord>& records, const std::vector<std::string>& levels) {
  const std::size_t n = std::max<std::size_t>(levels.size(), 1);
  std::vector<double> sum(n, 0.0), count(n, 0.0);
  for (const auto& r : records) {
    const int l = level_index(levels, r);
    if (r.status == Status::invalid || l < 0) continue;
    sum[static_cast<std::size_t>(l)] += r.wall_s;
    count[static_cast<std::size_t>(l)] += 1;
  }
  std::vector<double> cost(n, std::nan(""));
  for (std::size_t l = 0; l < n; ++l)
    if (count[l] > 0) cost[l] = sum[l] / count[l];
  return cost;
}

InitialDesign initial_design(const DesignSpace& space, int n, std::uint64_t seed, const DesignSet& seen) {
  InitialDesign out{{}, std::mt19937_64(seed)};
  for (auto& d : space.latin_hypercube(static_cast<std::size_t>(n), out.rng))
    if (!seen.contains(d)) out.designs.push_back(std::move(d));
  return out;
}

std::optional<Design> random_new_design(const DesignSpace& space, const DesignSet& seen, std::mt19937_64& rng) {
  for (int attempt = 0; attempt < 2000; ++attempt) {
    Design d = space.random(rng);
    if (!seen.contains(d) && space.invalid_reason(d).empty()) return d;
  }
  return std::nullopt;
}

std::vector<double> initial_reference_point(const std::vector<EvaluationRecord>& records, int initial, std::size_t m) {
  std::vector<std::vector<double>> first;
  int counted = 0;
  for (const auto& r : records) {
    if (r.status == Status::invalid) continue;
    if (r.status == Status::ok && r.means.size() == m) first.push_back(r.means);
    if (++counted >= initial && !first.empty()) return automatic_reference_point(first, m);
  }
  return {};
}

void check_search(const SearchSpec& spec, const SearchOptions& options) {
  auto p = options.problems();
  if (spec.objectives.empty()) p.push_back("a search needs at least one objective");
  if (!options.reference_point.empty() && options.reference_point.size() != spec.objectives.size())
    p.push_back("reference point has " + std::to_string(options.reference_point.size()) + " values for " +
                std::to_string(spec.objectives.size()) + " objectives");
  if (!p.empty()) throw core::InputError(p);
}

std::unique_ptr<Archive> open_search_archive(const SearchSpec& spec, const SearchOptions& options,
                                             std::vector<double>& ref, const ArchiveOptions& extra) {
  ArchiveOptions ao = extra;
  ao.resume = options.resume;
  ao.overwrite = options.overwrite;
  ao.allow_version_change = options.allow_version_change;
  ao.objectives = spec.objectives;
  ao.variables.clear();
  for (const auto& v : spec.space.variables()) ao.variables.push_back(v.name);
  ao.identity = options.identity;
  ao.levels = options.levels;
  // the seed decides the initial design and every evaluation's seed: a resume with another one would be a
  // different search
  ao.identity["search.seed"] = std::to_string(options.seed);
  auto archive = std::make_unique<Archive>(options.archive_path, spec.definition(), ao);
  ref = archive->reference_point();
  if (!options.reference_point.empty()) {
    if (ref.empty()) {
      ref = options.reference_point;
      archive->set_reference_point(ref);
    } else if (ref != options.reference_point) {
      throw core::InputError("archive " + options.archive_path + ": it holds another hypervolume reference point than this search's");
    }
  }
  return archive;
}

std::string SearchSpec::definition() const {
  std::string s = "variables:\n" + space.definition() + "objectives (minimised):";
  for (const auto& o : objectives) s += " " + o;
  return s + "\n";
}

std::vector<std::string> SearchOptions::problems() const {
  std::vector<std::string> p;
  if (budget < 0) p.push_back("budget must be >= 0 (got " + std::to_string(budget) + ")");
  if (batch_q < 1) p.push_back("batch must be >= 1 (got " + std::to_string(batch_q) + ")");
  if (jobs < 1) p.push_back("jobs must be >= 1 (got " + std::to_string(jobs) + ")");
  if (initial_designs < 0) p.push_back("initial_designs must be >= 0 (got " + std::to_string(initial_designs) + ")");
  if (initial_high_designs < 0)
    p.push_back("initial_high_designs must be >= 0 (got " + std::to_string(initial_high_designs) + ")");
  if (!(cpu_budget_s >= 0) || !std::isfinite(cpu_budget_s))
    p.push_back("CPU budget must be a number of seconds >= 0 (0: none; got " + std::to_string(cpu_budget_s) + ")");
  if (!(cheap_cpu_share_max > 0 && cheap_cpu_share_max <= 1))
    p.push_back("cheap levels' CPU share cap must be in (0, 1] (got " + std::to_string(cheap_cpu_share_max) + ")");
  for (std::size_t i = 0; i < levels.size(); ++i) {
    if (levels[i].empty()) p.push_back("fidelity level " + std::to_string(i) + " has an empty name");
    for (std::size_t j = 0; j < i; ++j)
      if (levels[j] == levels[i]) p.push_back("fidelity level name '" + levels[i] + "' is given twice");
  }
  return p;
}

std::vector<double> automatic_reference_point(const std::vector<std::vector<double>>& values, std::size_t m) {
  std::vector<double> lo(m, std::numeric_limits<double>::infinity()), hi(m, -std::numeric_limits<double>::infinity());
  for (const auto& v : values) {
    if (v.size() != m) continue;
    for (std::size_t k = 0; k < m; ++k) {
      lo[k] = std::min(lo[k], v[k]);
      hi[k] = std::max(hi[k], v[k]);
    }
  }
  std::vector<double> ref(m, 1.0);
  for (std::size_t k = 0; k < m; ++k) {
    if (!std::isfinite(hi[k])) continue;
    const double range = hi[k] - lo[k];
    ref[k] = hi[k] + (range > 0 ? 0.1 * range : 1e-12 + 0.1 * std::abs(hi[k]));
  }
  return ref;
}

std::vector<Design> propose_batch(const SearchSpec& spec, const std::vector<EvaluationRecord>& finished,
                                  const std::vector<Design>& running, std::size_t q, const std::vector<double>& ref,
                                  const SearchOptions& options, ProposalState& state) {
  const auto& space = spec.space;
  const std::size_t m = spec.objectives.size();
  DesignSet seen(space);
  for (const auto& r : finished) seen.insert(r.design);
  for (const auto& d : running) seen.insert(d);
  std::vector<Design> out;
  const TrainingData data = collect(spec, finished);
  if (data.designs.size() < 2) {
    while (out.size() < q) {
      auto d = random_new_design(space, seen, state.rng);
      if (!d) break;
      seen.insert(*d);
      out.push_back(std::move(*d));
    }
    return out;
  }
  std::vector<GaussianProcess> models = fit_models(data, options, state);

  // The incumbent: observed means, or the posterior means at the evaluated designs when noise is present.
  const auto n = data.designs.size();
  std::vector<Point> values(n, Point(m));
  std::vector<Design> designs = data.designs;
  for (std::size_t k = 0; k < m; ++k) {
    Eigen::VectorXd mean, var;
    if (data.noisy) models[k].predict(data.x, mean, var);
    for (std::size_t i = 0; i < n; ++i) values[i][k] = data.noisy ? mean[static_cast<Eigen::Index>(i)] : data.y(i, k);
  }
  Eigen::MatrixXd fantasy_x(0, space.encoded_size());
  auto fantasise = [&](const Design& d) {
    const Eigen::VectorXd z = space.encode(d);
    Point f(m);
    for (std::size_t k = 0; k < m; ++k) f[k] = models[k].predict(z).mean;
    for (std::size_t k = 0; k < m; ++k) models[k].add_observation(z, f[k]);
    values.push_back(f);
    designs.push_back(d);
    fantasy_x.conservativeResize(fantasy_x.rows() + 1, Eigen::NoChange);
    fantasy_x.row(fantasy_x.rows() - 1) = z.transpose();
  };
  for (const auto& d : running) fantasise(d);

  for (std::size_t j = 0; j < q; ++j) {
    std::vector<Design> bases;
    for (auto i : pareto_front(values)) bases.push_back(designs[i]);
    std::optional<Design> chosen;
    const bool use_ehvi = options.acquisition.kind == AcquisitionOptions::Kind::ehvi ||
                          (options.acquisition.kind == AcquisitionOptions::Kind::automatic && m >= 2 && m <= 3);
    if (use_ehvi) {
      const BoxDecomposition boxes = non_dominated_boxes(values, ref);
      const Acquisition acq = make_ehvi(models, boxes);
      chosen = maximise(spec, acq, bases, seen, options.acquisition, state.rng);
    } else {
      // ParEGO (Knowles 2006): a random weight vector, the augmented Chebyshev scalarisation of the objectives
      // scaled to their observed ranges, one GP on it, expected improvement.
      std::vector<double> w(m), lo(m, std::numeric_limits<double>::infinity()),
          hi(m, -std::numeric_limits<double>::infinity());
      std::exponential_distribution<double> e(1.0);
      double sum = 0;
      for (auto& x : w) sum += (x = e(state.rng));
      for (auto& x : w) x /= sum;
      for (const auto& v : values)
        for (std::size_t k = 0; k < m; ++k) {
          lo[k] = std::min(lo[k], v[k]);
          hi[k] = std::max(hi[k], v[k]);
        }
      const auto total = static_cast<Eigen::Index>(values.size());
      Eigen::MatrixXd x(total, space.encoded_size());
      x.topRows(static_cast<Eigen::Index>(n)) = data.x;
      x.bottomRows(fantasy_x.rows()) = fantasy_x;
      Eigen::VectorXd s(total), noise = Eigen::VectorXd::Zero(total);
      for (Eigen::Index i = 0; i < total; ++i) {
        // observed values for the real evaluations (the scalarised GP models its own noise), fantasies otherwise
        Point f = values[static_cast<std::size_t>(i)];
        if (i < static_cast<Eigen::Index>(n))
          for (std::size_t k = 0; k < m; ++k) f[k] = data.y(i, static_cast<Eigen::Index>(k));
        s[i] = augmented_chebyshev(scaled(f, lo, hi), w, options.acquisition.parego_rho);
        if (i < static_cast<Eigen::Index>(n))
          for (std::size_t k = 0; k < m; ++k) {
            // first-order noise of the scalarisation: every weight can be the active max, so bound it by (1 + rho)
            const double g = (1.0 + options.acquisition.parego_rho) * w[k] / std::max(hi[k] - lo[k], 1e-12);
            noise[i] += g * g * data.se2(i, static_cast<Eigen::Index>(k));
          }
      }
      GpFitOptions g = options.gp;
      g.seed = state.rng();
      const GaussianProcess model = GaussianProcess::fit(x, s, noise, g, state.scalarised_hyper);
      state.scalarised_hyper = model.hyperparameters();
      double best = std::numeric_limits<double>::infinity();
      Eigen::VectorXd mean, var;
      if (data.noisy) model.predict(x, mean, var);
      for (Eigen::Index i = 0; i < total; ++i) best = std::min(best, data.noisy ? mean[i] : s[i]);
      const Acquisition acq = make_ei(model, best);
      chosen = maximise(spec, acq, bases, seen, options.acquisition, state.rng);
    }
    if (!chosen) chosen = random_new_design(space, seen, state.rng);
    if (!chosen) break;
    seen.insert(*chosen);
    out.push_back(*chosen);
    if (j + 1 < q) fantasise(*chosen);
  }
  return out;
}

std::vector<LevelDesign> propose_fidelity_batch(const SearchSpec& spec, const std::vector<EvaluationRecord>& finished,
                                                const std::vector<LevelDesign>& running, std::size_t q,
                                                const std::vector<double>& ref, const SearchOptions& options,
                                                ProposalState& state) {
  const auto& space = spec.space;
  const std::size_t m = spec.objectives.size();
  const auto& names = options.levels;
  if (names.size() < 2) throw std::invalid_argument("propose_fidelity_batch: needs two or more fidelity levels");
  const int nl = static_cast<int>(names.size()), top = nl - 1;
  // Designs already run (or running) at each level; an invalid design is run at none.
  std::vector<DesignSet> seen(static_cast<std::size_t>(nl), DesignSet(space));
  std::vector<std::vector<const EvaluationRecord*>> rows(static_cast<std::size_t>(nl));
  for (const auto& r : finished) {
    const int l = level_index(names, r);
    if (l < 0) {
      for (auto& s : seen) s.insert(r.design);
      continue;
    }
    seen[static_cast<std::size_t>(l)].insert(r.design);
    if (r.status == Status::ok && r.means.size() == m) rows[static_cast<std::size_t>(l)].push_back(&r);
  }
  for (const auto& r : running) seen.at(static_cast<std::size_t>(r.level)).insert(r.design);

  // Costs are measured, never assumed: each level's mean wall time per evaluation in the archive (the initial
  // design runs every level, so each has some once it is in).
  const std::vector<double> cost = measured_level_costs(finished, names);
  std::vector<double> cpu = level_cpu_seconds(finished, names);
  auto expected = [&](int l) { return std::isfinite(cost[static_cast<std::size_t>(l)]) ? cost[static_cast<std::size_t>(l)] : 0.0; };
  for (const auto& r : running) cpu[static_cast<std::size_t>(r.level)] += expected(r.level);

  std::vector<LevelDesign> out;
  auto random_at = [&](int level) {
    auto d = random_new_design(space, seen[static_cast<std::size_t>(level)], state.rng);
    if (!d) return false;
    seen[static_cast<std::size_t>(level)].insert(*d);
    cpu[static_cast<std::size_t>(level)] += expected(level);
    out.push_back({std::move(*d), level});
    return true;
  };
  // The levels the models are fitted on: those with ok data and a measured cost, the full level among them.
  std::vector<int> used;
  for (int l = 0; l < nl; ++l)
    if (rows[static_cast<std::size_t>(l)].size() >= 1 && std::isfinite(cost[static_cast<std::size_t>(l)])) used.push_back(l);
  if (used.empty() || used.back() != top || rows[static_cast<std::size_t>(top)].size() < 2) {
    // nothing to fit the full level on yet (its initial runs failed): more full-fidelity data first
    while (out.size() < q && random_at(top)) {
    }
    return out;
  }
  const auto nu = static_cast<int>(used.size());
  bool noisy = false;
  std::vector<CoKriging> models;
  state.cokriging_hyper.resize(m);
  for (std::size_t k = 0; k < m; ++k) {
    std::vector<FidelityData> data;
    for (int l : used) {
      const auto& lr = rows[static_cast<std::size_t>(l)];
      FidelityData d;
      const auto n = static_cast<Eigen::Index>(lr.size());
      d.x.resize(n, space.encoded_size());
      d.y.resize(n);
      d.standard_error.resize(n);
      for (Eigen::Index i = 0; i < n; ++i) {
        d.x.row(i) = space.encode(lr[static_cast<std::size_t>(i)]->design).transpose();
        d.y[i] = lr[static_cast<std::size_t>(i)]->means[k];
        const auto& se = lr[static_cast<std::size_t>(i)]->stderrs;
        d.standard_error[i] = k < se.size() ? se[k] : 0.0;
        if (std::isfinite(d.standard_error[i]) && d.standard_error[i] > 0) noisy = true;
      }
      data.push_back(std::move(d));
    }
    GpFitOptions g = options.gp;
    g.seed = state.rng();
    const auto& warm = state.cokriging_hyper[k];
    models.push_back(CoKriging::fit(std::move(data), g, warm && static_cast<int>(warm->kernels.size()) == nu ? &*warm : nullptr));
    state.cokriging_hyper[k] = models.back().hyperparameters();
  }
  // The full-fidelity incumbent: observed means, or the posterior means there when the data are noisy.
  std::vector<Point> values;
  for (const auto* r : rows[static_cast<std::size_t>(top)]) {
    Point p(m);
    for (std::size_t k = 0; k < m; ++k) p[k] = noisy ? models[k].predict(space.encode(r->design)).mean : r->means[k];
    values.push_back(std::move(p));
  }
  // Kriging believer: a running or just chosen evaluation is observed at its posterior mean at its level.
  auto fantasise = [&](const Design& d, int level) {
    const auto at = std::find(used.begin(), used.end(), level);
    if (at == used.end()) return;
    const int i = static_cast<int>(at - used.begin());
    const Eigen::VectorXd z = space.encode(d);
    Point f(m);
    for (std::size_t k = 0; k < m; ++k) f[k] = models[k].predict(z, i).mean;
    for (std::size_t k = 0; k < m; ++k) models[k].add_observation(i, z, f[k]);
    if (level == top) values.push_back(f);
  };
  for (const auto& r : running) fantasise(r.design, r.level);

  for (std::size_t j = 0; j < q; ++j) {
    std::vector<double> c(static_cast<std::size_t>(nu));
    double spent = 0, cheap = 0;
    for (int l = 0; l < nl; ++l) {
      spent += cpu[static_cast<std::size_t>(l)];
      if (l < top) cheap += cpu[static_cast<std::size_t>(l)];
    }
    for (int i = 0; i < nu; ++i) {
      const int l = used[static_cast<std::size_t>(i)];
      // a measured 0 s (a trivial evaluator) would divide by zero; a microsecond is below any real run
      c[static_cast<std::size_t>(i)] = std::max(cost[static_cast<std::size_t>(l)], 1e-6);
      // the cap on the cheap levels' share: such a level is then priced out, and the full level wins
      if (l < top && cheap + c[static_cast<std::size_t>(i)] > options.cheap_cpu_share_max * (spent + c[static_cast<std::size_t>(i)]))
        c[static_cast<std::size_t>(i)] = 1e300;
    }
    FidelityAcquisitionOptions fo;
    fo.candidates = options.acquisition.random_candidates;
    fo.polish_starts = options.acquisition.polish_starts;
    fo.polish_evaluations = options.acquisition.polish_evaluations;
    fo.seed = state.rng();
    FidelityChoice choice;
    std::vector<const CoKriging*> ptrs;
    for (const auto& model : models) ptrs.push_back(&model);
    if (options.fidelity_rule == FidelityRule::design_then_level) {
      const double best = m == 1 ? effective_best(models[0]) : std::nan("");
      choice = choose_design_then_level(ptrs, m == 1 ? BoxDecomposition{} : non_dominated_boxes(values, ref), best, c, fo);
    } else if (m == 1) {
      choice = choose_design_and_level(models[0], effective_best(models[0]), c, fo);
    } else {
      choice = choose_design_and_level(ptrs, non_dominated_boxes(values, ref), c, fo);
    }
    int level = used.at(static_cast<std::size_t>(std::clamp(choice.level, 0, nu - 1)));
    // The relaxed optimum may round onto a design already run, running or chosen at its level (a corner the
    // kriging believer leaves attractive because the cheaper level's variance there is not reduced by a
    // full-fidelity fantasy), or break the constraint: the best-scored candidate that is a new valid design at
    // its level and at every level above it (a cheap run of a design whose full-fidelity value is known or
    // coming reports nothing), among the maximiser's pool, polish starts and polished maxima, at a level the cap
    // does not price out. Only when none is, a random new design at the chosen level (never an invalid row).
    std::optional<Design> d;
    for (const auto& cand : choice.ranked) {
      if (cand.x.size() != space.encoded_size() || cand.level < 0 || cand.level >= nu) continue;
      if (c[static_cast<std::size_t>(cand.level)] >= 1e300) continue;
      const int l = used[static_cast<std::size_t>(cand.level)];
      Design e = space.decode(cand.x);
      bool taken = false;
      for (int above = l; above < nl && !taken; ++above) taken = seen[static_cast<std::size_t>(above)].contains(e);
      if (taken || !space.invalid_reason(e).empty()) continue;
      d = std::move(e);
      level = l;
      break;
    }
    if (!d) {
      if (!random_at(level)) break;
    } else {
      if (options.fidelity_rule == FidelityRule::design_then_level) {
        // The cheaper levels whose emulator its cross-validation contradicts at d run there too, first (nested
        // designs, nested_levels); they take no slot of their own, the queue holds them.
        const auto li = static_cast<int>(std::find(used.begin(), used.end(), level) - used.begin());
        for (int nested : nested_levels(ptrs, space.encode(*d), li, c)) {
          const int l = used[static_cast<std::size_t>(nested)];
          if (seen[static_cast<std::size_t>(l)].contains(*d)) continue;
          seen[static_cast<std::size_t>(l)].insert(*d);
          cpu[static_cast<std::size_t>(l)] += expected(l);
          out.push_back({*d, l, true});
          if (j + 1 < q) fantasise(*d, l);
        }
      }
      seen[static_cast<std::size_t>(level)].insert(*d);
      cpu[static_cast<std::size_t>(level)] += expected(level);
      out.push_back({*d, level});
    }
    if (j + 1 < q) fantasise(out.back().design, level);
  }
  return out;
}

SearchResult summarise(const SearchSpec& spec, std::vector<EvaluationRecord> evaluations, const SearchOptions& o) {
  SearchResult res;
  const std::size_t m = spec.objectives.size();
  res.evaluations = std::move(evaluations);
  res.front_values.assign(res.evaluations.size(), {});
  std::vector<std::vector<double>> observed;
  std::vector<std::size_t> ok_index;
  // only full-fidelity rows are reported (a cheap level's values are biased estimates of the full one's)
  const bool multi = o.levels.size() >= 2;
  std::vector<EvaluationRecord> full;
  for (std::size_t i = 0; i < res.evaluations.size(); ++i) {
    const auto& r = res.evaluations[i];
    if (r.status == Status::ok && r.means.size() == m) {
      ++res.ok;
      if (multi && r.level != o.levels.back()) continue;
      if (multi) full.push_back(r);
      ok_index.push_back(i);
      observed.push_back(r.means);
      res.front_values[i] = r.means;
    } else if (r.status == Status::invalid) {
      ++res.invalid;
    } else {
      ++res.failed;
    }
  }
  res.reference_point = o.reference_point.empty() ? automatic_reference_point(observed, m) : o.reference_point;
  const TrainingData data = collect(spec, multi ? full : res.evaluations);
  if (data.noisy && data.designs.size() >= 2) {
    ProposalState state;
    state.rng.seed(o.seed ^ 0x5eedull);
    const auto models = fit_models(data, o, state);
    for (std::size_t k = 0; k < m; ++k) {
      Eigen::VectorXd mean, var;
      models[k].predict(data.x, mean, var);
      for (std::size_t i = 0; i < ok_index.size(); ++i) res.front_values[ok_index[i]][k] = mean[static_cast<Eigen::Index>(i)];
    }
  }
  std::vector<Point> pts;
  for (auto i : ok_index) pts.push_back(res.front_values[i]);
  for (auto j : pareto_front(pts)) res.pareto.push_back(ok_index[j]);
  std::vector<Point> front;
  for (auto i : res.pareto) front.push_back(res.front_values[i]);
  res.hypervolume = hypervolume(front, res.reference_point);
  std::vector<Point> observed_front;
  for (auto j : pareto_front(observed)) observed_front.push_back(observed[j]);
  res.observed_hypervolume = hypervolume(observed_front, res.reference_point);
  return res;
}

SearchResult run_search(const SearchSpec& spec, const Evaluator& evaluator, const SearchOptions& options) {
  if (options.levels.size() >= 2)
    throw core::InputError("a multi-fidelity search (" + std::to_string(options.levels.size()) +
                           " fidelity levels) needs an evaluator that takes the level");
  return run_search(spec, at_any_level(evaluator), options);
}

SearchResult run_search(const SearchSpec& spec, const LevelEvaluator& evaluator, const SearchOptions& options) {
  check_search(spec, options);
  const auto t0 = Clock::now();
  const auto& space = spec.space;
  const std::size_t m = spec.objectives.size();
  const auto& names = options.levels;
  const bool multi = names.size() >= 2;
  const int nl = multi ? static_cast<int>(names.size()) : 1;
  auto name_of = [&](int level) { return names.empty() ? std::string() : names[static_cast<std::size_t>(level)]; };
  // the rows that are reported: every row in single fidelity, the full level's in multi-fidelity
  auto reported = [&](const EvaluationRecord& r) { return !multi || r.level == names.back(); };
  std::vector<double> ref;
  const std::unique_ptr<Archive> archive_holder = open_search_archive(spec, options, ref);
  Archive& archive = *archive_holder;
  std::vector<EvaluationRecord> records = archive.load();
  // designs run (or invalid) at each level; an invalid design is run at none
  std::vector<DesignSet> seen(static_cast<std::size_t>(nl), DesignSet(space));
  std::vector<double> level_cpu(static_cast<std::size_t>(nl), 0.0);
  double cpu_s = 0;
  int finished = 0;
  for (const auto& r : records) {
    const int l = level_index(names, r);
    if (l < 0 && r.status != Status::invalid)
      throw core::InputError("archive " + options.archive_path + ": row id " + std::to_string(r.id) + ": fidelity level '" + r.level +
                             "' is not one of the archive's levels");
    if (l < 0) {
      for (auto& s : seen) s.insert(r.design);
    } else {
      seen[static_cast<std::size_t>(l)].insert(r.design);
    }
    if (r.status != Status::invalid) {
      ++finished;
      cpu_s += r.wall_s;
      level_cpu[static_cast<std::size_t>(l)] += r.wall_s;
    }
  }
  const int resumed_with = finished;
  const double resumed_cpu_s = cpu_s;
  auto unix_now = [] { return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count(); };
  auto note = [&](std::string line) {
    if (!options.progress) return;
    Progress p;
    p.note = std::move(line);
    p.finished = finished;
    p.budget = options.budget;
    p.elapsed_s = std::chrono::duration<double>(Clock::now() - t0).count();
    p.cpu_s = cpu_s;
    p.level_cpu_s = level_cpu;
    options.progress(p);
  };
  // Reservations handed out by ask and never told: the expired ones are run here first, the live ones are
  // running elsewhere (fantasised, never run here); both are in the budget. (ask refuses a multi-fidelity
  // search, so its archive has none.) Each is taken canonical, as tell stores it: one written by an outside
  // driver or an older liftopt can hold another value in an inactive variable. A search stores a design once
  // (DesignSpace::same), so a reservation the same as an evaluated design is ended as told by that evaluation,
  // and of reservations the same as each other (twins) the first expired one is run and the others are ended
  // with its result; twins all live are left to their tells (the first told is stored, tell refuses the rest).
  std::deque<Reservation> expired;
  std::map<std::int64_t, std::vector<Reservation>> twins_of;  // reservation run here -> its twins, ended with it
  std::vector<Design> live;  // one per design: what is fantasised as running elsewhere
  int live_reservations = 0;
  int ended_with_a_run = 0;  // twins of an expired reservation run here
  // a row of a design the search does not run, with the reason
  auto invalid_row = [&](const Design& d, std::string design_json, std::string reason) {
    EvaluationRecord r;
    r.design = d;
    r.design_json = std::move(design_json);
    r.status = Status::invalid;
    r.error = std::move(reason);
    if (!multi) r.level = name_of(0);
    return r;
  };
  // A reservation that is no design of this search (outside a domain, a choice the space lacks, refused by the
  // constraint), expired or live, is never run: its result could not be stored as the design it names. It is
  // ended as told by an invalid row holding the reason, as the search records an invalid design of its own (one
  // already stored with its values serves), in one transaction; the row id.
  auto end_invalid = [&](const Reservation& r, const std::string& reason, double now) {
    archive.begin();
    try {
      const std::int64_t row = end_reservation_as_invalid(archive, records, r, reason, multi ? std::string() : name_of(0), now);
      archive.commit();
      for (auto& s : seen) s.insert(r.design);
      return row;
    } catch (...) {
      archive.rollback();
      throw;
    }
  };
  {
    const double expiry = archive.reservation_expiry_s();
    const double now = unix_now();
    std::vector<std::vector<Reservation>> groups;  // untold reservations of one design each, in id order
    for (auto& r : archive.reservations()) {
      if (r.told()) continue;
      // its inactive variables canonical, its active values as stored: a value outside its domain is found
      // invalid here rather than clamped into a design no one reserved
      r.design = space.canonical_inactive(std::move(r.design));
      if (auto reason = space.invalid_reason(r.design); !reason.empty()) {
        const std::int64_t row = end_invalid(r, reason, now);
        note("reservation " + std::to_string(r.id) + " " + r.design_json + " is not a design of this search (" + reason +
             "): ended as told by invalid row " + std::to_string(row) + ", never run");
        continue;
      }
      r.design_json = space.to_json(r.design);
      const auto twin = std::find_if(records.begin(), records.end(), [&](const EvaluationRecord& e) {
        return level_index(names, e) <= 0 && space.same(e.design, r.design);
      });
      if (twin != records.end()) {
        archive.mark_told(r.id, twin->id, now);
        note("reservation " + std::to_string(r.id) + " " + r.design_json + " is the same design as evaluation " +
             std::to_string(twin->id) + " (" + status_name(twin->status) + "): ended as told by it, not run again");
        continue;
      }
      const auto group = std::find_if(groups.begin(), groups.end(), [&](const auto& g) { return space.same(g.front().design, r.design); });
      if (group == groups.end()) groups.push_back({std::move(r)});
      else group->push_back(std::move(r));
    }
    for (auto& g : groups) {
      seen[0].insert(g.front().design);
      const auto run = std::find_if(g.begin(), g.end(), [&](const Reservation& r) { return r.reserved_at_s + expiry <= now; });
      if (run == g.end()) {
        live.push_back(g.front().design);
        live_reservations += static_cast<int>(g.size());
        continue;
      }
      auto& twins = twins_of[run->id];
      for (auto& r : g)
        if (r.id != run->id) twins.push_back(r);
      ended_with_a_run += static_cast<int>(twins.size());
      expired.push_back(std::move(*run));
    }
  }
  // What the reservations come to, after the notes of those ended above: counted as they run or wait (and as
  // the budget counts them), not as they stand in the archive.
  if (const int waiting = static_cast<int>(expired.size()) + live_reservations; waiting > 0)
    note(core::counted(waiting, "design", "designs") + " handed out by liftopt ask " + (waiting == 1 ? "waits for its" : "wait for their") +
         " result: " + std::to_string(expired.size()) + " expired (run first, each with its seed" +
         (ended_with_a_run > 0 ? "; " + std::to_string(ended_with_a_run) + " more the same design as " + (expired.size() == 1 ? "it" : "one of them") +
                                     ", ended with its result"
                               : std::string()) +
         "), " + std::to_string(live_reservations) +
         " live (counted as running and in the budget, not run here; tell their results after this search)");

  const int n_init = initial_design_count(space, options);
  const int n_high = multi ? initial_high_design_count(space, options) : 0;
  // Fixes the reference point (SearchOptions::reference_point) once the first initial evaluations are in: in
  // multi-fidelity those of the full level (the cheap levels' values are not the ones reported).
  auto fix_reference_point = [&] {
    if (!ref.empty()) return;
    if (multi) {
      std::vector<EvaluationRecord> full;
      for (const auto& r : records)
        if (r.status != Status::invalid && reported(r)) full.push_back(r);
      ref = initial_reference_point(full, n_high, m);
    } else {
      ref = initial_reference_point(records, n_init, m);
    }
    if (!ref.empty()) archive.set_reference_point(ref);
  };
  fix_reference_point();
  auto current_reference = [&](const std::vector<std::vector<double>>& values) {
    return ref.empty() ? automatic_reference_point(values, m) : ref;
  };
  // The initial design: the Latin hypercube at level 0, and (multi-fidelity) its first n_high valid designs at
  // every higher level, each without the designs already run there.
  InitialDesign start = initial_design(space, n_init, options.seed, multi ? DesignSet(space) : seen[0]);
  std::deque<LevelDesign> initial;
  {
    std::vector<Design> nested;
    for (auto& d : start.designs) {
      if (multi && static_cast<int>(nested.size()) < n_high && space.invalid_reason(space.canonical(d)).empty()) nested.push_back(d);
      if (!seen[0].contains(d)) initial.push_back({std::move(d), 0});
    }
    for (int l = 1; l < nl; ++l)
      for (const auto& d : nested)
        if (!seen[static_cast<std::size_t>(l)].contains(d)) initial.push_back({d, l});
  }
  std::mt19937_64& rng = start.rng;
  std::deque<LevelDesign> queue;
  ProposalState state;
  state.rng.seed(splitmix64(options.seed));

  const auto jobs = static_cast<std::size_t>(options.jobs);
  auto executor = options.make_executor ? options.make_executor(evaluator, jobs)
                  : options.executor == ExecutorKind::processes ? make_process_pool(evaluator, jobs)
                                                                : make_thread_pool(evaluator, jobs);
  if (!executor) throw core::InputError("make_executor returned no executor");
  struct Pending {
    Design design;
    std::uint64_t seed = 0;
    int level = 0;
  };
  std::map<std::uint64_t, Pending> pending;                // ticket -> what runs
  std::map<std::uint64_t, std::int64_t> reservation_of;  // ticket -> reservation id
  std::uint64_t next_ticket = 1;
  int submitted = finished + static_cast<int>(expired.size()) + live_reservations, empty_refills = 0;
  bool exhausted = false;
  auto within_budget = [&] {
    return submitted < options.budget && (options.cpu_budget_s <= 0 || cpu_s < options.cpu_budget_s);
  };

  auto record_invalid = [&](const Design& d, std::string reason) {
    bool fresh = false;
    for (auto& s : seen) fresh = s.insert(d) || fresh;
    if (!fresh) return;
    EvaluationRecord r = invalid_row(d, space.to_json(d), std::move(reason));
    archive.append(r);
    records.push_back(std::move(r));
  };
  auto ok_values = [&] {
    std::vector<std::vector<double>> v;
    for (const auto& r : records)
      if (r.status == Status::ok && r.means.size() == m && reported(r)) v.push_back(r.means);
    return v;
  };
  // multi-fidelity: the costs are measured, so no proposal before every level has a finished evaluation
  auto every_level_measured = [&] {
    const auto cost = measured_level_costs(records, names);
    return std::all_of(cost.begin(), cost.end(), [](double c) { return std::isfinite(c); });
  };

  // A nested run (a cheaper level's run of the design of the run after it) is worth its CPU only with that run,
  // so a group at the front of the queue goes whole, or, when the budget would end inside it, its chosen run goes
  // alone: that is the run the level rule chose, and the nested ones only correct the cheaper levels' emulators
  // at its design, while it alone still informs the models (and, at full fidelity, the front). The CPU budget
  // is not spent beyond to finish a group: a group starts whole only when the CPU spent, with the
  // expected cost (each level's mean wall time) of the running evaluations and of its nested runs, stays below
  // it; its chosen run then starts like any other once they are in, unless the budget is spent by then.
  auto keep_groups_whole = [&] {
    auto chosen = queue.begin();
    while (chosen != queue.end() && chosen->nested) ++chosen;
    if (chosen == queue.end()) return;
    const int runs = static_cast<int>(chosen - queue.begin()) + 1;
    std::string why;
    if (options.budget - submitted < runs) {
      why = "the budget has room for " + core::counted(options.budget - submitted, "more run", "more runs");
    } else if (options.cpu_budget_s > 0) {
      const auto cost = measured_level_costs(records, names);
      double expected = 0;
      for (const auto& [t, p] : pending) expected += cost[static_cast<std::size_t>(p.level)];
      for (auto it = queue.begin(); it != chosen; ++it) expected += cost[static_cast<std::size_t>(it->level)];
      if (!(cpu_s + expected < options.cpu_budget_s))
        why = "the CPU budget of " + core::format_general(options.cpu_budget_s, 6) + " s would be spent before it (" +
              core::format_general(cpu_s, 6) + " s spent, " + core::format_general(expected, 3) + " s expected of the running and nested runs)";
    }
    if (why.empty()) return;
    std::string dropped;
    for (auto it = queue.begin(); it != chosen; ++it) dropped += (dropped.empty() ? "" : ", ") + name_of(it->level);
    note(space.to_json(chosen->design) + " runs at " + name_of(chosen->level) + " alone, without its nested " +
         (runs == 2 ? "run at " : "runs at ") + dropped + ": " + why);
    queue.erase(queue.begin(), chosen);
  };

  for (;;) {
    while (executor->running() < executor->capacity() && (within_budget() || !expired.empty()) && !exhausted) {
      if (!expired.empty()) {  // counted in `submitted` already, with its own seed
        Reservation r = std::move(expired.front());
        expired.pop_front();
        pending[next_ticket] = {r.design, r.seed, 0};
        reservation_of[next_ticket] = r.id;
        executor->submit(Job{next_ticket++, std::move(r.design), r.seed, 0});
        continue;
      }
      if (queue.empty()) {
        if (!initial.empty()) {
          queue.push_back(std::move(initial.front()));
          initial.pop_front();
        } else if (!multi) {
          std::vector<Design> running = live;
          for (const auto& [t, p] : pending) running.push_back(p.design);
          const auto q = static_cast<std::size_t>(std::min(options.batch_q, options.budget - submitted));
          const auto point = current_reference(ok_values());
          for (auto& d : propose_batch(spec, records, running, q, point, options, state)) queue.push_back({std::move(d), 0});
          if (queue.empty()) {
            if (++empty_refills >= 3) exhausted = true;
            continue;
          }
          empty_refills = 0;
        } else {
          if (!every_level_measured() && executor->running() > 0) break;  // wait for the initial runs' wall times
          std::vector<LevelDesign> running;
          for (const auto& [t, p] : pending) running.push_back({p.design, p.level});
          const auto q = static_cast<std::size_t>(std::min(options.batch_q, options.budget - submitted));
          const auto point = current_reference(ok_values());
          for (auto& d : propose_fidelity_batch(spec, records, running, q, point, options, state)) queue.push_back(std::move(d));
          if (queue.empty()) {
            if (++empty_refills >= 3) exhausted = true;
            continue;
          }
          empty_refills = 0;
        }
      }
      if (queue.front().nested) keep_groups_whole();
      const int level = queue.front().level;
      Design d = space.canonical(std::move(queue.front().design));
      queue.pop_front();
      if (seen[static_cast<std::size_t>(level)].contains(d)) continue;
      bool in_flight = false;
      for (const auto& [t, p] : pending) in_flight = in_flight || (p.level == level && space.same(p.design, d));
      if (in_flight) continue;
      if (auto reason = space.invalid_reason(d); !reason.empty()) {
        record_invalid(d, std::move(reason));
        if (auto r = random_new_design(space, seen[static_cast<std::size_t>(level)], rng)) queue.push_front({std::move(*r), level});
        continue;
      }
      Job job{next_ticket++, d, evaluation_seed(options.seed, static_cast<std::uint64_t>(submitted)), level};
      pending[job.ticket] = {d, job.seed, level};
      seen[static_cast<std::size_t>(level)].insert(d);
      executor->submit(std::move(job));
      ++submitted;
    }
    if (executor->running() == 0) break;
    JobResult res = executor->wait();
    auto it = pending.find(res.ticket);
    if (it == pending.end()) continue;
    EvaluationRecord r;
    r.design = it->second.design;
    r.seed = it->second.seed;
    const int level = it->second.level;
    r.level = name_of(level);
    r.design_json = space.to_json(r.design);
    pending.erase(it);
    r.wall_s = res.wall_s;
    if (res.ok && res.evaluation.means.size() != m) {
      res.ok = false;
      res.error = "evaluator returned " + std::to_string(res.evaluation.means.size()) + " objectives, expected " +
                  std::to_string(m);
    }
    if (res.ok) {
      r.status = Status::ok;
      r.means = res.evaluation.means;
      r.stderrs = res.evaluation.stderrs;
      r.stderrs.resize(m, 0.0);
      r.extra_json = res.evaluation.extra_json;
    } else {
      r.status = Status::failed;
      r.error = res.error;
    }
    std::vector<std::string> ended;  // twins of a reservation run here, noted after its evaluation's line
    if (const auto told = reservation_of.find(res.ticket); told != reservation_of.end()) {
      // the evaluation and the end of its reservation in one transaction: neither is lost nor doubled by a kill
      // (its twins too: they end with this result)
      const double now = unix_now();
      const auto& twins = twins_of[told->second];
      archive.begin();
      try {
        archive.append(r);
        archive.mark_told(told->second, r.id, now);
        for (const auto& t : twins) archive.mark_told(t.id, r.id, now);
        archive.commit();
      } catch (...) {
        archive.rollback();
        throw;
      }
      for (const auto& t : twins)
        ended.push_back("reservation " + std::to_string(t.id) + " " + t.design_json + " is the same design as reservation " +
                        std::to_string(told->second) + ", run here: ended as told by its evaluation " + std::to_string(r.id) +
                        ", not run again");
      twins_of.erase(told->second);
      reservation_of.erase(told);
    } else {
      archive.append(r);
    }
    records.push_back(r);
    ++finished;
    cpu_s += r.wall_s;
    level_cpu[static_cast<std::size_t>(level)] += r.wall_s;
    fix_reference_point();
    if (options.progress) {
      Progress p;
      p.record = &records.back();
      p.finished = finished;
      p.budget = options.budget;
      const auto values = ok_values();
      p.hypervolume = hypervolume(values, current_reference(values));
      p.elapsed_s = std::chrono::duration<double>(Clock::now() - t0).count();
      const int done_here = finished - resumed_with;
      p.remaining_s = done_here > 0 ? p.elapsed_s / done_here * std::max(0, options.budget - finished) : 0.0;
      // with a CPU budget the search may stop long before its evaluation budget: the sooner of the two, from this
      // session's rate of CPU (the evaluations' wall times) per wall second
      if (options.cpu_budget_s > 0 && cpu_s > resumed_cpu_s && p.elapsed_s > 0)
        p.remaining_s = std::min(p.remaining_s, std::max(0.0, options.cpu_budget_s - cpu_s) * p.elapsed_s / (cpu_s - resumed_cpu_s));
      p.cpu_s = cpu_s;
      p.level_cpu_s = level_cpu;
      options.progress(p);
    }
    for (auto& line : ended) note(std::move(line));
  }
  executor.reset();
  SearchOptions fixed = options;
  fixed.reference_point = ref;
  SearchResult result = summarise(spec, std::move(records), fixed);
  result.exhausted = exhausted;
  result.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  return result;
}

}  // namespace liftopt::optimizer
