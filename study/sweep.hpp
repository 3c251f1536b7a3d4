#pragma once
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "optimizer/archive.hpp"
#include "optimizer/executor.hpp"
#include "study/document.hpp"
#include "study/spec.hpp"

/// A sweep: a grid of designs, each its typed values on the base settings, every one simulated in its own worker
/// process and committed to the sweep's archive as it finishes.
namespace liftopt::study {

/// One design of the grid and, once done, its result.
struct SweepPoint {
  std::vector<KeyValue> values;  ///< the swept keys' typed values
  std::string label;
  nlohmann::json design = nlohmann::json::object();  ///< {"lifters.count": 4, ...}: the swept keys, typed
  MillSpec config;
  optimizer::Status status = optimizer::Status::ok;
  bool done = false;
  bool from_archive = false;
  std::string error;
  nlohmann::json result;  ///< evaluation_json of an ok design
  double wall_s = 0;
};

/// The sweep's archive: every finished design is committed as it finishes, so a killed sweep resumes where it
/// stopped. The only place that talks to optimizer::Archive. A design's identity is its typed `design` JSON;
/// the archive's numeric key is a 52-bit hash of it (exact in a double), which stays the same when a grid grows.
class SweepArchive {
 public:
  SweepArchive(const std::string& path, const std::string& definition, const optimizer::ArchiveOptions& options)
      : archive_(path, definition, options) {
    for (optimizer::EvaluationRecord& r : archive_.load()) stored_.emplace(r.design_json, std::move(r));
  }

  /// Fills `p` from the archive when it holds its design; false when it does not.
  bool restore(SweepPoint& p) const {
    const auto it = stored_.find(p.design.dump());
    if (it == stored_.end()) return false;
    const optimizer::EvaluationRecord& r = it->second;
    p.status = r.status;
    p.error = r.error;
    p.wall_s = r.wall_s;
    p.done = true;
    p.from_archive = true;
    if (r.status == optimizer::Status::ok) {
      p.result = nlohmann::json::parse(r.extra_json, nullptr, false);
      if (!p.result.is_object()) p.status = optimizer::Status::failed, p.error = "the archive's stored result is unreadable";
    }
    return true;
  }

  /// Stores and commits a finished design.
  void store(const SweepPoint& p) {
    optimizer::EvaluationRecord r;
    r.design_json = p.design.dump();
    r.design.values = {static_cast<double>(hash52(r.design_json))};
    r.status = p.status;
    r.extra_json = p.status == optimizer::Status::ok ? p.result.dump() : "";
    r.error = p.error;
    r.wall_s = p.wall_s;
    r.seed = static_cast<std::uint64_t>(p.config.run.seed);
    archive_.append(r);
  }

 private:
  static std::uint64_t hash52(const std::string& s) {
    std::uint64_t h = 14695981039346656037ull;
    for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
    return h >> 12;
  }
  optimizer::Archive archive_;
  std::map<std::string, optimizer::EvaluationRecord> stored_;
};

/// Restores each point the archive holds, records every point whose layout breaks a geometry rule as `invalid`
/// (never simulated) and returns the indices of the points left to simulate.
std::vector<std::size_t> restore_or_check(std::vector<SweepPoint>& points, SweepArchive& archive);

/// What simulates one point of `points`: the design is its index, the result its evaluation_json in extra_json.
/// The same on every MPI rank that built the same points.
optimizer::Evaluator sweep_evaluator(const std::vector<SweepPoint>& points);

/// Builds another executor than the process pool (the MPI ranks) over an evaluator.
using MakeExecutor = std::function<std::unique_ptr<optimizer::Executor>(const optimizer::Evaluator&)>;

/// Simulates the points `todo`, `jobs` at a time, one worker process each (a crash or the out-of-memory killer is
/// one failed design, not a failed sweep), each committed to `archive` as it finishes and then passed to
/// `finished`. A point whose run.threads is 0 gets the cores shared out among the jobs. With `make_executor` its
/// executor runs them instead; when it has no worker left, the points not run are failed and not stored (a
/// --resume runs them).
void simulate_points(std::vector<SweepPoint>& points, const std::vector<std::size_t>& todo, SweepArchive& archive,
                     int jobs, const std::function<void(const SweepPoint&)>& finished, const MakeExecutor& make_executor = {});

}  // namespace liftopt::study
