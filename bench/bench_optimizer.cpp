// Optimizer figures. Default: Google Benchmark of choosing the next batch with 200 points in the archive.
// `bench_optimizer --table [--seeds N] [--first-seed S] [--budget B] [--problems zdt1,zdt2] [--noise F] [--parego] [--batch q]`: the ZDT/DTLZ table
// (median HV / HV_true over seeds), which takes minutes and so is not a test.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "optimizer/search.hpp"
#include "optimizer/test_problems.hpp"

namespace opt = liftopt::optimizer;

namespace {

// 200 evaluated ZDT1 designs (random, 6 variables), as the archive of a search in progress.
struct Archive200 {
  opt::SearchSpec spec;
  std::vector<opt::EvaluationRecord> records;
  explicit Archive200(int objectives) {
    const auto problem = opt::test_problem(objectives == 2 ? "zdt1" : "dtlz2");
    std::vector<opt::Variable> vars;
    for (int i = 0; i < 6; ++i) vars.push_back({"x" + std::to_string(i), opt::Continuous{0, 1}, {}});
    spec = {opt::DesignSpace(vars), {}};
    for (int k = 0; k < objectives; ++k) spec.objectives.push_back("f" + std::to_string(k));
    std::mt19937_64 rng(7);
    for (int i = 0; i < 200; ++i) {
      opt::EvaluationRecord r;
      r.design = spec.space.random(rng);
      r.means = problem.evaluate(r.design.values);
      r.stderrs.assign(r.means.size(), 0.0);
      records.push_back(r);
    }
  }
};

void propose(benchmark::State& state) {
  const int objectives = static_cast<int>(state.range(0));
  const auto q = static_cast<std::size_t>(state.range(1));
  Archive200 a(objectives);
  opt::SearchOptions o;
  const std::vector<double> ref(static_cast<std::size_t>(objectives), 1.1);
  opt::ProposalState ps;
  for (auto _ : state) {
    ps = opt::ProposalState{};  // cold hyperparameter fit each time: the worst case
    auto batch = opt::propose_batch(a.spec, a.records, {}, q, ref, o, ps);
    benchmark::DoNotOptimize(batch);
  }
}
BENCHMARK(propose)->Args({2, 1})->Args({2, 4})->Args({3, 1})->Args({3, 4})->Unit(benchmark::kMillisecond)
    ->Iterations(3);

int table(int argc, char** argv) {
  int seeds = 10, budget = 100;
  double noise = 0;
  bool parego = false;
  int batch = 1;
  std::string problems = "zdt1,zdt2,zdt3,dtlz2";
  std::uint64_t first_seed = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&] { return i + 1 < argc ? std::string(argv[++i]) : std::string(); };
    if (a == "--seeds") seeds = std::stoi(next());
    if (a == "--first-seed") first_seed = std::stoull(next());
    if (a == "--budget") budget = std::stoi(next());
    if (a == "--noise") noise = std::stod(next());
    if (a == "--problems") problems = next();
    if (a == "--parego") parego = true;
    if (a == "--batch") batch = std::stoi(next());
  }
  std::stringstream ss(problems);
  std::string name;
  std::printf("batch q = %d\n", batch);
  std::printf("problem acquisition noise budget seeds median_ratio min_ratio max_ratio median_wall_s median_cpu_s\n");
  while (std::getline(ss, name, ',')) {
    std::vector<double> ratio, wall, cpu;
    for (int s = 0; s < seeds; ++s) {
      opt::TestRunOptions o;
      o.problem = name;
      o.budget = budget;
      o.seed = first_seed + static_cast<std::uint64_t>(s);
      o.noise_fraction = noise;
      o.batch_q = batch;
      if (parego) o.search.acquisition.kind = opt::AcquisitionOptions::Kind::parego;
      const std::clock_t c0 = std::clock();
      const auto r = opt::run_test_problem(o);
      cpu.push_back(double(std::clock() - c0) / CLOCKS_PER_SEC);
      ratio.push_back(r.hypervolume_ratio);
      wall.push_back(r.wall_seconds);
      std::fprintf(stderr, "%s seed %llu: HV %.5f ratio %.4f evals %d wall %.1f s cpu %.1f s\n", name.c_str(),
                   static_cast<unsigned long long>(o.seed), r.hypervolume, r.hypervolume_ratio, r.evaluations,
                   r.wall_seconds, cpu.back());
    }
    auto median = [](std::vector<double> v) {
      std::sort(v.begin(), v.end());
      const auto n = v.size();
      return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
    };
    std::printf("%s %s %.3f %d %d %.4f %.4f %.4f %.1f %.1f\n", name.c_str(), parego ? "parego" : "auto", noise,
                budget, seeds, median(ratio), *std::min_element(ratio.begin(), ratio.end()),
                *std::max_element(ratio.begin(), ratio.end()), median(wall), median(cpu));
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i)
    if (std::strcmp(argv[i], "--table") == 0) return table(argc, argv);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
