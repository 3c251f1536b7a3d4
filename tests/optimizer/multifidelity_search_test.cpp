// The multi-fidelity search (run_search with fidelity levels): what it stores, reports and chooses.
#include <gtest/gtest.h>

#include <chrono>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

#include "core/error.hpp"
#include "optimizer/multifidelity_problems.hpp"
#include "optimizer/search.hpp"
#include "search_testing.hpp"

namespace opt = liftopt::optimizer;

namespace {

using opt::testing::temp_path;

opt::SearchSpec problem_spec(const opt::MultiFidelityProblem& p) {
  std::vector<opt::Variable> vars;
  for (int i = 0; i < p.variables; ++i) vars.push_back({"x" + std::to_string(i + 1), opt::Continuous{0, 1}, {}});
  std::vector<std::string> objectives;
  for (int k = 0; k < p.objectives; ++k) objectives.push_back("f" + std::to_string(k + 1));
  return {opt::DesignSpace(std::move(vars)), objectives};
}

// The problem at a level, taking `sleep_ms[level]` of wall time (the search measures its costs, so a test that
// wants a cost ratio must spend it).
opt::LevelEvaluator problem_evaluator(const opt::MultiFidelityProblem& p, std::vector<int> sleep_ms) {
  return [p, sleep_ms](const opt::Design& d, std::uint64_t, int level) {
    std::this_thread::sleep_for(std::chrono::milliseconds(sleep_ms.at(static_cast<std::size_t>(level))));
    const auto f = p.evaluate(d.values, level);
    return opt::Evaluation{f, std::vector<double>(f.size(), 0.0), ""};
  };
}

// the shared small search, in threads (the level evaluators sleep rather than compute)
opt::SearchOptions quick(int budget) {
  auto o = opt::testing::quick(budget);
  o.executor = opt::ExecutorKind::threads;
  return o;
}

// The same with the two levels every two-level test runs: "cheap", then "full".
opt::SearchOptions two_levels(int budget) {
  auto o = quick(budget);
  o.levels = {"cheap", "full"};
  return o;
}

// Archive-like records of a problem: `n_low` designs at level 0 and the first `n_high` of them at level 1, each
// with the given wall time.
std::vector<opt::EvaluationRecord> records_of(const opt::MultiFidelityProblem& p, const opt::SearchSpec& spec, int n_low,
                                              int n_high, double low_s, double high_s) {
  std::mt19937_64 rng(7);
  const auto designs = spec.space.latin_hypercube(static_cast<std::size_t>(n_low), rng);
  std::vector<opt::EvaluationRecord> out;
  auto add = [&](const opt::Design& d, int level) {
    opt::EvaluationRecord r;
    r.id = static_cast<std::int64_t>(out.size()) + 1;
    r.design = d;
    r.means = p.evaluate(d.values, level);
    r.stderrs.assign(r.means.size(), 0.0);
    r.wall_s = level == 0 ? low_s : high_s;
    r.level = level == 0 ? "cheap" : "full";
    out.push_back(r);
  };
  for (const auto& d : designs) add(d, 0);
  for (int i = 0; i < n_high; ++i) add(designs[static_cast<std::size_t>(i)], 1);
  return out;
}

}  // namespace

// With a single level the level-aware search is the single-fidelity one: the same designs, seeds and values in
// the same order (only each row's level name is added).
TEST(MultiFidelitySearch, OneLevelIsTheSingleFidelitySearch) {
  const auto p = opt::multifidelity_problem("zdt1_mf");
  const auto spec = problem_spec(p);
  auto o = quick(14);
  o.reference_point = p.reference_point;
  const opt::Evaluator plain = [p](const opt::Design& d, std::uint64_t) {
    const auto f = p.evaluate(d.values, 1);
    return opt::Evaluation{f, std::vector<double>(f.size(), 0.0), ""};
  };
  const auto single = opt::run_search(spec, plain, o);
  o.levels = {"full"};
  // the one level is the problem's full one; the search hands it level 0
  const opt::LevelEvaluator at_level = [plain](const opt::Design& d, std::uint64_t seed, int level) {
    EXPECT_EQ(level, 0);
    return plain(d, seed);
  };
  const auto one = opt::run_search(spec, at_level, o);
  ASSERT_EQ(single.evaluations.size(), one.evaluations.size());
  for (std::size_t i = 0; i < single.evaluations.size(); ++i) {
    EXPECT_EQ(one.evaluations[i].design, single.evaluations[i].design) << "row " << i;
    EXPECT_EQ(one.evaluations[i].seed, single.evaluations[i].seed) << "row " << i;
    EXPECT_EQ(one.evaluations[i].means, single.evaluations[i].means) << "row " << i;
    EXPECT_EQ(single.evaluations[i].level, "");
    EXPECT_EQ(one.evaluations[i].level, "full");
  }
  EXPECT_EQ(one.pareto, single.pareto);
  EXPECT_EQ(one.hypervolume, single.hypervolume);
}

// The reported front, its hypervolume and summarise hold full-fidelity rows only, although the cheap level's
// biased values (zdt1_mf's cheap level sits below the full one in places) would dominate some of them; the
// initial design runs its nested subset at both levels, so the same design is stored once per level.
// Both level rules; the check that the filter matters needs cheap rows that would dominate, which augmented EI's
// many cheap runs give on this problem.
class FrontNeverHoldsALowLevelPoint : public ::testing::TestWithParam<opt::FidelityRule> {};

TEST_P(FrontNeverHoldsALowLevelPoint, UnderEitherRule) {
  const auto p = opt::multifidelity_problem("zdt1_mf");
  const auto spec = problem_spec(p);
  auto o = two_levels(22);
  o.fidelity_rule = GetParam();
  o.reference_point = p.reference_point;
  o.archive_path = temp_path("front.sqlite");
  std::vector<std::string> progress_levels;
  o.progress = [&](const opt::Progress& pr) {
    EXPECT_EQ(pr.level_cpu_s.size(), 2u);
    // a note (e.g. a nested pair cut at the budget's end, which depends on the measured costs) has no record
    if (pr.record) progress_levels.push_back(pr.record->level);
  };
  const auto r = opt::run_search(spec, problem_evaluator(p, {1, 5}), o);
  ASSERT_EQ(r.evaluations.size(), 22u);
  int cheap = 0, full = 0;
  for (const auto& e : r.evaluations) (e.level == "cheap" ? cheap : full) += 1;
  EXPECT_GE(cheap, 8);
  EXPECT_GE(full, opt::initial_high_design_count(spec.space, o));
  ASSERT_FALSE(r.pareto.empty());
  for (auto i : r.pareto) EXPECT_EQ(r.evaluations[i].level, "full") << "front row " << i;
  for (std::size_t i = 0; i < r.evaluations.size(); ++i)
    if (r.evaluations[i].level == "cheap") {
      EXPECT_TRUE(r.front_values[i].empty()) << "row " << i;
    }
  // the first nested designs are stored at both levels
  EXPECT_EQ(r.evaluations[0].design, r.evaluations[8].design);
  EXPECT_EQ(r.evaluations[8].level, "full");
  // the cheap level alone would have made another front: the filter is what keeps it out
  const auto all_levels = opt::summarise(spec, r.evaluations, [&] {
    auto s = o;
    s.levels.clear();
    return s;
  }());
  bool cheap_on_unfiltered_front = false;
  for (auto i : all_levels.pareto) cheap_on_unfiltered_front = cheap_on_unfiltered_front || r.evaluations[i].level == "cheap";
  if (GetParam() == opt::FidelityRule::augmented_ei) {
    EXPECT_TRUE(cheap_on_unfiltered_front);
  }
  const auto again = opt::summarise(spec, r.evaluations, o);
  EXPECT_EQ(again.pareto, r.pareto);
  EXPECT_EQ(again.hypervolume, r.hypervolume);
  EXPECT_EQ(progress_levels.size(), 22u);
  const auto stored = opt::read_archive(o.archive_path);
  EXPECT_EQ(stored.levels, o.levels);
  EXPECT_EQ(stored.meta.at("schema_version"), "4");
  ASSERT_EQ(stored.evaluations.size(), 22u);
  for (std::size_t i = 0; i < 22; ++i) EXPECT_EQ(stored.evaluations[i].level, r.evaluations[i].level);
}
INSTANTIATE_TEST_SUITE_P(MultiFidelitySearch, FrontNeverHoldsALowLevelPoint,
                         ::testing::Values(opt::FidelityRule::design_then_level, opt::FidelityRule::augmented_ei));

// With equal measured costs the augmented EI never prefers the cheap level (its correlation with the full level
// is at most 1): every proposal is at full fidelity, also with the CPU cap out of the way. With the cheap level
// twenty times cheaper it is chosen, so the first assertion is about the costs, not a search that never goes cheap.
TEST(MultiFidelitySearch, EqualCostsChooseFullFidelity) {
  const auto p = opt::multifidelity_problem("forrester");
  const auto spec = problem_spec(p);
  auto o = two_levels(40);
  o.cheap_cpu_share_max = 1.0;
  {
    opt::ProposalState state;
    const auto equal = records_of(p, spec, 8, 4, 2.0, 2.0);
    const auto chosen = opt::propose_fidelity_batch(spec, equal, {}, 4, {}, o, state);
    ASSERT_EQ(chosen.size(), 4u);
    for (const auto& c : chosen) EXPECT_EQ(c.level, 1);
  }
  opt::ProposalState state;
  const auto cheap = records_of(p, spec, 8, 4, 0.1, 2.0);
  int cheap_choices = 0;
  for (const auto& c : opt::propose_fidelity_batch(spec, cheap, {}, 4, {}, o, state)) cheap_choices += c.level == 0;
  EXPECT_GE(cheap_choices, 1);
}

// The design-then-level rule screens a design at the cheap level; the same batch must not also run it at full
// fidelity before the screening is in (the kriging believer's fantasy at the cheap level moves the next choice).
// The one exception is a nested pair (nested_levels): a design chosen at full fidelity, with its cheap run
// queued just before it.
TEST(MultiFidelitySearch, DesignThenLevelNeverRunsOneDesignAtTwoLevelsInABatchButAsANestedPair) {
  const auto p = opt::multifidelity_problem("forrester");
  const auto spec = problem_spec(p);
  auto o = two_levels(40);
  o.cheap_cpu_share_max = 1.0;
  o.fidelity_rule = opt::FidelityRule::design_then_level;
  opt::ProposalState state;
  const auto records = records_of(p, spec, 8, 4, 0.1, 2.0);
  const auto chosen = opt::propose_fidelity_batch(spec, records, {}, 4, {}, o, state);
  int screened = 0, slots = 0, pairs = 0;
  for (std::size_t i = 0; i < chosen.size(); ++i) {
    const bool nested = i + 1 < chosen.size() && chosen[i + 1].design == chosen[i].design;
    if (nested) {
      EXPECT_EQ(chosen[i].level, 0) << "proposal " << i;
      EXPECT_EQ(chosen[i + 1].level, 1) << "proposal " << i + 1;
    }
    slots += !nested;
    pairs += nested;
    screened += chosen[i].level == 0 && !nested;
    for (std::size_t j = 0; j + 1 < i; ++j) EXPECT_FALSE(chosen[i].design == chosen[j].design) << "proposals " << j << " and " << i;
  }
  EXPECT_EQ(slots, 4);
  EXPECT_GE(screened, 1);  // the rule did screen (the cheap level is 20 times cheaper and knows little of x > 0.5)
  // and nested: 8 cheap Forrester points leave its emulator errors well above what it claims at the full runs
  EXPECT_GE(pairs, 1);
}

// The cap on the cheap levels' CPU share: once they have taken more than it, every proposal is at full
// fidelity whatever their price; the measured costs are the archive rows' mean wall times.
TEST(MultiFidelitySearch, CheapLevelsCpuShareIsCapped) {
  const auto p = opt::multifidelity_problem("forrester");
  const auto spec = problem_spec(p);
  auto o = two_levels(40);
  const auto records = records_of(p, spec, 8, 4, 0.1, 2.0);  // cheap share 0.8 s of 8.8 s
  const auto cost = opt::measured_level_costs(records, o.levels);
  EXPECT_DOUBLE_EQ(cost[0], 0.1);
  EXPECT_DOUBLE_EQ(cost[1], 2.0);
  o.cheap_cpu_share_max = 0.05;  // below the 9 % already spent cheap
  opt::ProposalState state;
  const auto chosen = opt::propose_fidelity_batch(spec, records, {}, 4, {}, o, state);
  ASSERT_EQ(chosen.size(), 4u);
  for (const auto& c : chosen) EXPECT_EQ(c.level, 1);
  // a design run cheap before may be chosen at full fidelity; never one already run at its level
  for (const auto& c : chosen)
    for (const auto& r : records)
      if (r.level == "full") {
        EXPECT_FALSE(r.design == c.design);
      }
}

// A resumed multi-fidelity search keeps every stored row, continues with the stored levels to the same budget,
// and starts from the CPU seconds the archive's rows measured. (The rows are not those of an uninterrupted run:
// the costs are measured wall times, which differ from run to run.)
TEST(MultiFidelitySearch, ResumedSearchContinuesWithTheStoredLevelsAndCosts) {
  const auto p = opt::multifidelity_problem("forrester");
  const auto spec = problem_spec(p);
  auto o = two_levels(16);
  o.archive_path = temp_path("resume.sqlite");
  const auto first = opt::run_search(spec, problem_evaluator(p, {1, 8}), o);
  ASSERT_EQ(first.evaluations.size(), 16u);
  const auto stored_cpu = opt::level_cpu_seconds(first.evaluations, o.levels);
  o.budget = 22;
  o.resume = true;
  std::vector<std::vector<double>> cpu_seen;
  o.progress = [&](const opt::Progress& pr) { cpu_seen.push_back(pr.level_cpu_s); };
  const auto resumed = opt::run_search(spec, problem_evaluator(p, {1, 8}), o);
  ASSERT_EQ(resumed.evaluations.size(), 22u);
  for (std::size_t i = 0; i < first.evaluations.size(); ++i) {
    EXPECT_EQ(resumed.evaluations[i].design, first.evaluations[i].design);
    EXPECT_EQ(resumed.evaluations[i].level, first.evaluations[i].level);
    EXPECT_EQ(resumed.evaluations[i].wall_s, first.evaluations[i].wall_s);
  }
  for (std::size_t i = 16; i < 22; ++i)
    EXPECT_TRUE(resumed.evaluations[i].level == "cheap" || resumed.evaluations[i].level == "full");
  ASSERT_FALSE(cpu_seen.empty());
  for (std::size_t l = 0; l < 2; ++l) EXPECT_GE(cpu_seen.front()[l], stored_cpu[l]);
  for (auto i : resumed.pareto) EXPECT_EQ(resumed.evaluations[i].level, "full");
}

// Resuming with another level list (renamed, added or none) is refused listing every difference, and the
// archive is not written to.
TEST(MultiFidelitySearch, ChangedLevelListIsRefused) {
  const auto p = opt::multifidelity_problem("forrester");
  const auto spec = problem_spec(p);
  auto o = two_levels(12);
  o.archive_path = temp_path("levels.sqlite");
  opt::run_search(spec, problem_evaluator(p, {0, 0}), o);
  o.resume = true;
  o.budget = 14;
  o.levels = {"one", "two", "full"};
  try {
    opt::run_search(spec, problem_evaluator(p, {0, 0, 0}), o);
    FAIL() << "a changed level list was accepted";
  } catch (const liftopt::core::InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("fidelity level 0: archive \"cheap\", this run \"one\""), std::string::npos) << what;
    EXPECT_NE(what.find("fidelity level 1: archive \"full\", this run \"two\""), std::string::npos) << what;
    EXPECT_NE(what.find("fidelity level 2: archive (absent), this run \"full\""), std::string::npos) << what;
  }
  o.levels.clear();
  EXPECT_THROW(opt::run_search(spec, [](const opt::Design&, std::uint64_t) { return opt::Evaluation{{0.0}, {0.0}, ""}; }, o),
               liftopt::core::InputError);
  EXPECT_EQ(opt::read_archive(o.archive_path).evaluations.size(), 12u);
}

// Bad level lists are refused before anything runs.
TEST(MultiFidelitySearch, DuplicateOrEmptyLevelNamesAreRefused) {
  opt::SearchOptions o;
  o.levels = {"a", "", "a"};
  const auto problems = o.problems();
  ASSERT_EQ(problems.size(), 2u);
  EXPECT_NE(problems[0].find("empty name"), std::string::npos);
  EXPECT_NE(problems[1].find("'a' is given twice"), std::string::npos);
  o.levels = {"a", "b"};
  o.cheap_cpu_share_max = 0;
  o.cpu_budget_s = -1;
  EXPECT_EQ(o.problems().size(), 2u);
}

// A CPU budget stops the search once the evaluations' wall times add up to it, before the evaluation budget.
TEST(MultiFidelitySearch, CpuBudgetStopsTheSearch) {
  const auto p = opt::multifidelity_problem("forrester");
  const auto spec = problem_spec(p);
  auto o = two_levels(100);
  o.cpu_budget_s = 0.15;
  const auto r = opt::run_search(spec, problem_evaluator(p, {5, 20}), o);
  double cpu = 0;
  for (const auto& e : r.evaluations) cpu += e.wall_s;
  EXPECT_LT(r.evaluations.size(), 100u);
  EXPECT_GE(cpu, 0.15);
  // it stops at the first submission after the budget is reached: at most one evaluation's worth beyond
  EXPECT_LT(cpu - r.evaluations.back().wall_s, 0.15);
}

// With a CPU budget far below what the evaluation budget would take, the time left is the CPU budget's: 0.15 s
// of 5 and 20 ms runs, not 100 evaluations' worth (the progress line said "about 17 min left" on a 4 min search).
TEST(MultiFidelitySearch, TimeLeftFollowsTheCpuBudget) {
  const auto p = opt::multifidelity_problem("forrester");
  const auto spec = problem_spec(p);
  auto o = two_levels(100);
  o.cpu_budget_s = 0.15;
  double first_remaining_s = -1, by_evaluations_s = -1;
  o.progress = [&](const opt::Progress& g) {
    if (first_remaining_s >= 0) return;
    first_remaining_s = g.remaining_s;
    by_evaluations_s = g.elapsed_s / g.finished * (g.budget - g.finished);
  };
  opt::run_search(spec, problem_evaluator(p, {5, 20}), o);
  // after the first (5 ms) run the evaluation budget gives 99 x its wall time, the CPU budget about 29 x: whatever
  // the overheads, well under the evaluations' estimate
  EXPECT_GT(first_remaining_s, 0);
  EXPECT_LT(first_remaining_s, 0.6 * by_evaluations_s) << by_evaluations_s;
}

// The relaxed maximum of the acquisition rounds onto a design already run at its level only up to the
// maximiser's roundoff: a lab-mill batch ran count 8, height 0.012 m, face angle 5 deg (a corner of the box) twice
// at one level, two rows that print alike. Here the full level's best row sits 3e-9 inside the corner x = 1, the
// cheap level has no data near it (so the full level's variance there stays large, and a full-fidelity fantasy
// does not remove it) and the cheap level is priced out by the CPU-share cap: every proposal must still be a
// design not yet run, running or chosen at its level, the same up to same_design_tolerance of the range.
TEST(MultiFidelitySearch, ABatchNeverProposesADesignAlreadyRunAtItsLevel) {
  const opt::SearchSpec spec{opt::DesignSpace({{"x", opt::Continuous{0, 1}, {}}}), {"f"}};
  std::vector<opt::EvaluationRecord> finished;
  auto add = [&](double x, int level, double wall_s) {
    opt::EvaluationRecord r;
    r.id = static_cast<std::int64_t>(finished.size()) + 1;
    r.design.values = {x};
    r.means = {-x + (level == 0 ? 0.1 : 0.0)};
    r.stderrs = {0.0};
    r.wall_s = wall_s;
    r.level = level == 0 ? "cheap" : "full";
    finished.push_back(r);
  };
  for (double x : {0.0, 0.1, 0.2, 0.3, 0.4}) add(x, 0, 2.0);
  const double corner = 1.0 - 3e-9;
  for (double x : {0.1, 0.3, corner}) add(x, 1, 1.0);
  auto o = two_levels(30);
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    opt::ProposalState state;
    state.rng.seed(seed);
    const std::vector<opt::LevelDesign> running;
    const auto batch = opt::propose_fidelity_batch(spec, finished, running, 2, {}, o, state);
    ASSERT_EQ(batch.size(), 2u);
    for (std::size_t j = 0; j < batch.size(); ++j) {
      EXPECT_EQ(batch[j].level, 1) << "the cap prices the cheap level out";
      for (const auto& r : finished)
        if (opt::level_index(o.levels, r) == batch[j].level) {
          EXPECT_GT(std::abs(batch[j].design.values[0] - r.design.values[0]), 1e-6)
              << "seed " << seed << ": proposal " << j << " x = " << batch[j].design.values[0] << " is the row x = " << r.design.values[0];
        }
      for (std::size_t i = 0; i < j; ++i)
        if (batch[i].level == batch[j].level) {
          EXPECT_GT(std::abs(batch[j].design.values[0] - batch[i].design.values[0]), 1e-6)
              << "seed " << seed << ": the batch holds x = " << batch[j].design.values[0] << " twice";
        }
    }
    // not a random stand-in either: the next best new design is still at the corner the acquisition favours
    EXPECT_GT(batch[0].design.values[0], 0.9) << "seed " << seed;
  }
}

namespace {

// An archive at `o.archive_path` holding the initial design of a two-level search with options `o` as run_search
// runs it (the Latin hypercube cheap, its first nested designs at full fidelity), each run at the given wall
// time, so that the next proposal is known (the measured costs are the archive's): the stored records.
std::vector<opt::EvaluationRecord> initial_archive(const opt::MultiFidelityProblem& p, const opt::SearchSpec& spec,
                                                   const opt::SearchOptions& o, double cheap_s, double full_s) {
  std::vector<double> ref;
  const auto archive = opt::open_search_archive(spec, o, ref);
  const auto start = opt::initial_design(spec.space, opt::initial_design_count(spec.space, o), o.seed, opt::DesignSet(spec.space));
  auto add = [&](const opt::Design& d, int level) {
    opt::EvaluationRecord r;
    r.design = d;
    r.design_json = spec.space.to_json(d);
    r.means = p.evaluate(d.values, level);
    r.stderrs.assign(r.means.size(), 0.0);
    r.wall_s = level == 0 ? cheap_s : full_s;
    r.level = o.levels[static_cast<std::size_t>(level)];
    archive->append(r);
  };
  for (const auto& d : start.designs) add(d, 0);
  for (int i = 0; i < opt::initial_high_design_count(spec.space, o); ++i) add(start.designs[static_cast<std::size_t>(i)], 1);
  return archive->load();
}

// What run_search proposes first on such an archive: one slot (a budget one run above the archive's), the proposal
// state as a search starts it.
std::vector<opt::LevelDesign> first_proposal(const opt::SearchSpec& spec, const std::vector<opt::EvaluationRecord>& records,
                                             const opt::SearchOptions& o) {
  std::vector<opt::EvaluationRecord> full;
  for (const auto& r : records)
    if (r.level == o.levels.back()) full.push_back(r);
  opt::ProposalState state;
  state.rng.seed(opt::splitmix64(o.seed));
  return opt::propose_fidelity_batch(spec, records, {}, 1, opt::initial_reference_point(full, opt::initial_high_design_count(spec.space, o), spec.objectives.size()), o, state);
}

// The runs a search made (design and level, in order) and the notes it gave.
struct Made {
  std::vector<opt::LevelDesign> runs;
  std::vector<std::string> notes;
};

// Resumes the search of `o` on its archive, each run taking `sleep_ms` of wall time at either level.
Made resume(const opt::MultiFidelityProblem& p, const opt::SearchSpec& spec, opt::SearchOptions o, int sleep_ms) {
  Made out;
  std::mutex mutex;
  const opt::LevelEvaluator ev = [&](const opt::Design& d, std::uint64_t seed, int level) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      out.runs.push_back({d, level});
    }
    return problem_evaluator(p, {sleep_ms, sleep_ms})(d, seed, level);
  };
  o.resume = true;
  o.progress = [&](const opt::Progress& g) {
    if (!g.record) out.notes.push_back(g.note);
  };
  opt::run_search(spec, ev, o);
  return out;
}

// The two-level Forrester search of seed 1 whose first proposal after its initial design (8 cheap runs of 0.1 s,
// 3 full ones of 2 s: 6.8 CPU s) is a nested pair: a cheap run of x and the full run of x.
struct NestedPair {
  opt::MultiFidelityProblem problem = opt::multifidelity_problem("forrester");
  opt::SearchSpec spec = problem_spec(problem);
  opt::SearchOptions options = two_levels(12);
  opt::Design x;
  explicit NestedPair(const std::string& archive) {
    options.cheap_cpu_share_max = 1.0;
    options.archive_path = temp_path(archive);
    const auto chosen = first_proposal(spec, initial_archive(problem, spec, options, 0.1, 2.0), options);
    if (chosen.size() != 2 || !(chosen[0].design == chosen[1].design) || chosen[0].level != 0 || chosen[1].level != 1 || !chosen[0].nested)
      throw std::logic_error("the first proposal is no nested pair: the test's premise is gone");
    x = chosen[1].design;
  }
};

}  // namespace

// A budget with room for one run more when the next proposal is a nested pair (a cheap run of x, then the full
// run of x): the cheap run alone would be CPU spent for nothing (the search made it and stopped before the full
// one). The full run goes alone, with a note saying why.
TEST(MultiFidelitySearch, ABudgetEndingInsideANestedPairRunsItsFullRunAlone) {
  NestedPair pair("budget_pair.sqlite");
  const Made made = resume(pair.problem, pair.spec, pair.options, 0);
  ASSERT_EQ(made.runs.size(), 1u);
  EXPECT_EQ(made.runs[0].level, 1) << "ran the nested cheap run without its full run";
  EXPECT_EQ(made.runs[0].design, pair.x);
  ASSERT_EQ(made.notes.size(), 1u);
  EXPECT_EQ(made.notes[0], pair.spec.space.to_json(pair.x) + " runs at full alone, without its nested run at cheap: the budget has room for 1 more run");
}

// The same with a CPU budget: 6.85 s, of which the archive has spent 6.8 s. The pair would start (the budget is not
// spent), the 60 ms cheap run would spend it, and the full run would never start; the cheap level's measured
// 0.1 s says so beforehand, so the full run goes alone. The CPU budget is not exceeded to finish a pair.
TEST(MultiFidelitySearch, ACpuBudgetEndingInsideANestedPairRunsItsFullRunAlone) {
  NestedPair pair("cpu_pair.sqlite");
  pair.options.budget = 40;
  pair.options.cpu_budget_s = 6.85;
  const Made made = resume(pair.problem, pair.spec, pair.options, 60);
  ASSERT_EQ(made.runs.size(), 1u);
  EXPECT_EQ(made.runs[0].level, 1) << "ran the nested cheap run without its full run";
  EXPECT_EQ(made.runs[0].design, pair.x);
  ASSERT_EQ(made.notes.size(), 1u);
  EXPECT_EQ(made.notes[0], pair.spec.space.to_json(pair.x) +
                               " runs at full alone, without its nested run at cheap: the CPU budget of 6.85 s would be spent before it "
                               "(6.8 s spent, 0.1 s expected of the running and nested runs)");
}

// With room for the whole pair, both run, the cheap one first.
TEST(MultiFidelitySearch, ABudgetWithRoomForANestedPairRunsItWhole) {
  NestedPair pair("whole_pair.sqlite");
  pair.options.budget = 13;
  const Made made = resume(pair.problem, pair.spec, pair.options, 0);
  ASSERT_EQ(made.runs.size(), 2u);
  EXPECT_EQ(made.runs[0].level, 0);
  EXPECT_EQ(made.runs[1].level, 1);
  EXPECT_EQ(made.runs[0].design, pair.x);
  EXPECT_EQ(made.runs[1].design, pair.x);
  EXPECT_TRUE(made.notes.empty());
}
