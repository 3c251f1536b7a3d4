#include "optimizer/search.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <map>
#include <span>
#include <unordered_set>

#include "core/error.hpp"
#include "optimizer/acquisition.hpp"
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
  DesignSet in_pool;
  auto add = [&](Design d) {
    if (!seen.count(d) && in_pool.insert(d).second) pool.push_back(std::move(d));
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
    if (seen.count(p) || !space.invalid_reason(p).empty()) continue;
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

InitialDesign initial_design(const DesignSpace& space, int n, std::uint64_t seed, const DesignSet& seen) {
  InitialDesign out{{}, std::mt19937_64(seed)};
  for (auto& d : space.latin_hypercube(static_cast<std::size_t>(n), out.rng))
    if (!seen.count(d)) out.designs.push_back(std::move(d));
  return out;
}

std::optional<Design> random_new_design(const DesignSpace& space, const DesignSet& seen, std::mt19937_64& rng) {
  for (int attempt = 0; attempt < 2000; ++attempt) {
    Design d = space.random(rng);
    if (!seen.count(d) && space.invalid_reason(d).empty()) return d;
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
  DesignSet seen;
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

SearchResult summarise(const SearchSpec& spec, std::vector<EvaluationRecord> evaluations, const SearchOptions& o) {
  SearchResult res;
  const std::size_t m = spec.objectives.size();
  res.evaluations = std::move(evaluations);
  res.front_values.assign(res.evaluations.size(), {});
  std::vector<std::vector<double>> observed;
  std::vector<std::size_t> ok_index;
  for (std::size_t i = 0; i < res.evaluations.size(); ++i) {
    const auto& r = res.evaluations[i];
    if (r.status == Status::ok && r.means.size() == m) {
      ++res.ok;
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
  const TrainingData data = collect(spec, res.evaluations);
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
  check_search(spec, options);
  const auto t0 = Clock::now();
  const auto& space = spec.space;
  const std::size_t m = spec.objectives.size();
  std::vector<double> ref;
  const std::unique_ptr<Archive> archive_holder = open_search_archive(spec, options, ref);
  Archive& archive = *archive_holder;
  std::vector<EvaluationRecord> records = archive.load();
  DesignSet seen;
  int finished = 0;
  for (const auto& r : records) {
    seen.insert(r.design);
    if (r.status != Status::invalid) ++finished;
  }
  const int resumed_with = finished;
  // Reservations handed out by ask and never told: the expired ones are run here first, the live ones are
  // running elsewhere (fantasised, never run here); both are in the budget.
  std::deque<Reservation> expired;
  std::vector<Design> live;
  {
    const double expiry = archive.reservation_expiry_s();
    const double now = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
    for (auto& r : archive.reservations()) {
      if (r.told()) continue;
      seen.insert(r.design);
      if (r.reserved_at_s + expiry <= now) expired.push_back(std::move(r));
      else live.push_back(std::move(r.design));
    }
  }

  const int n_init = initial_design_count(space, options);
  // Fixes the reference point (SearchOptions::reference_point) once the first n_init evaluations are in.
  auto fix_reference_point = [&] {
    if (!ref.empty()) return;
    ref = initial_reference_point(records, n_init, m);
    if (!ref.empty()) archive.set_reference_point(ref);
  };
  fix_reference_point();
  auto current_reference = [&](const std::vector<std::vector<double>>& values) {
    return ref.empty() ? automatic_reference_point(values, m) : ref;
  };
  InitialDesign start = initial_design(space, n_init, options.seed, seen);
  std::deque<Design>& initial = start.designs;
  std::mt19937_64& rng = start.rng;
  std::deque<Design> queue;
  ProposalState state;
  state.rng.seed(splitmix64(options.seed));

  const auto jobs = static_cast<std::size_t>(options.jobs);
  auto executor = options.make_executor ? options.make_executor(evaluator, jobs)
                  : options.executor == ExecutorKind::processes ? make_process_pool(evaluator, jobs)
                                                                : make_thread_pool(evaluator, jobs);
  if (!executor) throw core::InputError("make_executor returned no executor");
  std::map<std::uint64_t, std::pair<Design, std::uint64_t>> pending;  // ticket -> design, seed
  std::map<std::uint64_t, std::int64_t> reservation_of;               // ticket -> reservation id
  std::uint64_t next_ticket = 1;
  int submitted = finished + static_cast<int>(expired.size() + live.size()), empty_refills = 0;
  bool exhausted = false;

  auto record_invalid = [&](const Design& d, std::string reason) {
    if (!seen.insert(d).second) return;
    EvaluationRecord r;
    r.design = d;
    r.design_json = space.to_json(d);
    r.status = Status::invalid;
    r.error = std::move(reason);
    archive.append(r);
    records.push_back(std::move(r));
  };
  auto ok_values = [&] {
    std::vector<std::vector<double>> v;
    for (const auto& r : records)
      if (r.status == Status::ok && r.means.size() == m) v.push_back(r.means);
    return v;
  };

  for (;;) {
    while (executor->running() < executor->capacity() && (submitted < options.budget || !expired.empty()) && !exhausted) {
      if (!expired.empty()) {  // counted in `submitted` already, with its own seed
        Reservation r = std::move(expired.front());
        expired.pop_front();
        pending[next_ticket] = {r.design, r.seed};
        reservation_of[next_ticket] = r.id;
        executor->submit(Job{next_ticket++, std::move(r.design), r.seed});
        continue;
      }
      if (queue.empty()) {
        if (!initial.empty()) {
          queue.push_back(std::move(initial.front()));
          initial.pop_front();
        } else {
          std::vector<Design> running = live;
          for (const auto& [t, p] : pending) running.push_back(p.first);
          const auto q = static_cast<std::size_t>(std::min(options.batch_q, options.budget - submitted));
          const auto point = current_reference(ok_values());
          for (auto& d : propose_batch(spec, records, running, q, point, options, state)) queue.push_back(std::move(d));
          if (queue.empty()) {
            if (++empty_refills >= 3) exhausted = true;
            continue;
          }
          empty_refills = 0;
        }
      }
      Design d = space.canonical(std::move(queue.front()));
      queue.pop_front();
      if (seen.count(d)) continue;
      bool in_flight = false;
      for (const auto& [t, p] : pending) in_flight = in_flight || p.first == d;
      if (in_flight) continue;
      if (auto reason = space.invalid_reason(d); !reason.empty()) {
        record_invalid(d, std::move(reason));
        if (auto r = random_new_design(space, seen, rng)) queue.push_front(std::move(*r));
        continue;
      }
      Job job{next_ticket++, d, evaluation_seed(options.seed, static_cast<std::uint64_t>(submitted))};
      pending[job.ticket] = {d, job.seed};
      seen.insert(d);
      executor->submit(std::move(job));
      ++submitted;
    }
    if (executor->running() == 0) break;
    JobResult res = executor->wait();
    auto it = pending.find(res.ticket);
    if (it == pending.end()) continue;
    EvaluationRecord r;
    r.design = it->second.first;
    r.seed = it->second.second;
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
    if (const auto told = reservation_of.find(res.ticket); told != reservation_of.end()) {
      // the evaluation and the end of its reservation in one transaction: neither is lost nor doubled by a kill
      archive.begin();
      try {
        archive.append(r);
        archive.mark_told(told->second, r.id,
                          std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count());
        archive.commit();
      } catch (...) {
        archive.rollback();
        throw;
      }
      reservation_of.erase(told);
    } else {
      archive.append(r);
    }
    records.push_back(r);
    ++finished;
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
      options.progress(p);
    }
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
