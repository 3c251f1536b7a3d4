#include "study/sweep.hpp"

#include <algorithm>
#include <memory>

#include "optimizer/executor.hpp"
#include "study/evaluation.hpp"
#include "study/identity.hpp"
#include "study/mill_case.hpp"

namespace liftopt::study {

namespace opt = liftopt::optimizer;

std::vector<std::size_t> restore_or_check(std::vector<SweepPoint>& points, SweepArchive& archive) {
  std::vector<std::size_t> todo;
  for (std::size_t i = 0; i < points.size(); ++i) {
    SweepPoint& p = points[i];
    if (archive.restore(p)) continue;
    // An invalid layout is never simulated: it is a finding of the sweep, recorded at once.
    if (const auto bad = layout_problems(p.config); !bad.empty()) {
      p.status = opt::Status::invalid;
      for (const auto& b : bad) p.error += (p.error.empty() ? "" : "; ") + b;
      p.done = true;
      archive.store(p);
      continue;
    }
    todo.push_back(i);
  }
  return todo;
}

opt::Evaluator sweep_evaluator(const std::vector<SweepPoint>& points) {
  return [&points](const opt::Design& d, std::uint64_t) {
    const SweepPoint& p = points.at(static_cast<std::size_t>(d.values.at(0)));
    return opt::Evaluation{{}, {}, evaluation_json(p.config, evaluate_config(p.config, false)).dump()};
  };
}

void simulate_points(std::vector<SweepPoint>& points, const std::vector<std::size_t>& todo, SweepArchive& archive,
                     int jobs, const std::function<void(const SweepPoint&)>& finished, const MakeExecutor& make_executor) {
  for (std::size_t i : todo)
    if (points[i].config.run.settings.threads == 0) points[i].config.run.settings.threads = threads_per_job(jobs);
  // One worker process per design: a crash (a signal, the out-of-memory killer) is one failed design, not a
  // failed sweep, and a killed sweep takes its workers with it.
  const opt::Evaluator evaluator = sweep_evaluator(points);
  const std::unique_ptr<opt::Executor> pool =
      make_executor ? make_executor(evaluator) : opt::make_process_pool(evaluator, static_cast<std::size_t>(std::max(1, jobs)));
  std::size_t next = 0;
  while (next < todo.size() || pool->running() > 0) {
    while (next < todo.size() && pool->running() < pool->capacity()) {
      const std::size_t i = todo[next++];
      pool->submit({i, opt::Design{{static_cast<double>(i)}}, static_cast<std::uint64_t>(points[i].config.run.seed)});
    }
    if (pool->running() == 0) {  // no worker left (every MPI rank stopped answering)
      for (; next < todo.size(); ++next) {
        SweepPoint& p = points.at(todo[next]);
        p.done = true;
        p.status = opt::Status::failed;
        p.error = "not run: no worker rank left (every one stopped answering); --resume runs it";
        finished(p);
      }
      break;
    }
    const opt::JobResult r = pool->wait();
    SweepPoint& p = points.at(r.ticket);
    p.done = true;
    p.wall_s = r.wall_s;
    if (r.ok) p.result = nlohmann::json::parse(r.evaluation.extra_json, nullptr, false);
    if (r.ok && p.result.is_object()) {
      p.status = opt::Status::ok;
    } else {
      p.status = opt::Status::failed;
      p.error = r.ok ? "the evaluation returned an unreadable result" : r.error;
    }
    archive.store(p);
    finished(p);
  }
}

}  // namespace liftopt::study
