#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "app/config.hpp"
#include "study/read_spec.hpp"
#include "app/commands.hpp"
#include "study/identity.hpp"
#include "study/evaluation.hpp"
#include "study/sweep.hpp"
#include "core/files.hpp"
#include "core/text.hpp"
#include "core/error.hpp"
#include "optimizer/archive.hpp"
#include "optimizer/executor.hpp"
#include "optimizer/mpi_executor.hpp"
#include "objectives/objective_table.hpp"

namespace liftopt::app {
namespace {

namespace opt = liftopt::optimizer;
using Point = study::SweepPoint;

struct Axis {
  std::string key;
  std::vector<std::string> values;
};

std::vector<Axis> parse_grids(const std::vector<std::string>& grids) {
  std::vector<Axis> axes;
  std::vector<std::string> problems;
  for (const auto& g : grids) {
    const auto eq = g.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == g.size()) {
      problems.push_back("--grid " + g + ": expected key=v1,v2,... (e.g. --grid lifters.count=4,6,8)");
      continue;
    }
    Axis a{g.substr(0, eq), {}};
    std::stringstream ss(g.substr(eq + 1));
    for (std::string v; std::getline(ss, v, ',');)
      if (!v.empty()) a.values.push_back(v);
    if (a.values.empty()) problems.push_back("--grid " + g + ": no values");
    for (const auto& b : axes)
      if (b.key == a.key) problems.push_back("--grid " + g + ": key " + a.key + " is swept twice");
    axes.push_back(a);
  }
  if (!problems.empty()) throw core::InputError(problems);
  if (axes.empty()) throw core::InputError("sweep: give at least one --grid key=v1,v2,...");
  return axes;
}

/// A swept value as JSON: a whole number as an integer, a finite number as a number, true/false as booleans, a
/// quoted TOML string without its quotes, anything else (a bare word such as rectangular, or inf) as text.
nlohmann::json typed_value(const std::string& v) {
  if (v == "true" || v == "false") return v == "true";
  if (v.size() >= 2 && v.front() == v.back() && (v.front() == '"' || v.front() == '\'')) return v.substr(1, v.size() - 2);
  std::string digits = v;
  digits.erase(std::remove(digits.begin(), digits.end(), '_'), digits.end());  // TOML allows 1_000
  const char* s = digits.c_str();
  char* end = nullptr;
  errno = 0;
  const long long i = std::strtoll(s, &end, 10);
  if (!digits.empty() && *end == '\0' && errno != ERANGE) return i;
  errno = 0;
  const double x = std::strtod(s, &end);
  if (!digits.empty() && *end == '\0' && std::isfinite(x)) return x;
  return v;
}

/// A JSON value as a table or CSV cell: text without quotes, numbers as JSON writes them.
std::string cell_text(const nlohmann::json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); }

/// `s` padded with spaces to `width` terminal columns (core::display_columns: "±" is two bytes, one column).
std::string pad(const std::string& s, std::size_t width) {
  const std::size_t n = core::display_columns(s);
  return s + std::string(width > n ? width - n : 0, ' ');
}

std::string progress_line(std::size_t k, std::size_t n, const Point& p) {
  std::ostringstream os;
  os << "  [" << k << "/" << n << "] " << p.label << ": ";
  if (p.status == opt::Status::ok) {
    const auto num = [&](std::string_view key) {
      const auto it = p.result.find(key);
      return it != p.result.end() && it->is_number() ? it->get<double>() : NAN;
    };
    const objectives::ObjectiveInfo& power = objectives::objective("net_power");
    os << core::format_estimate(num(power.json_key), num(power.json_stderr_key)) << " " << power.unit << ", "
       << core::format_number(p.wall_s, 3) << " s";
  } else {
    os << (p.status == opt::Status::invalid ? "INVALID (not simulated): " : "FAILED: ") << p.error;
  }
  return os.str();
}

}  // namespace

int run_sweep(const SweepOptions& o) {
  const std::vector<Axis> axes = parse_grids(o.grids);
  std::vector<Point> points(1);
  for (const Axis& a : axes) {
    std::vector<Point> next;
    for (const Point& p : points)
      for (const auto& v : a.values) {
        Point q = p;
        q.values.push_back({a.key, parse_setting_value("--grid " + a.key + "=" + v, v)});
        q.design[a.key] = typed_value(v);
        q.label += (q.label.empty() ? "" : ", ") + a.key.substr(a.key.find('.') + 1) + "=" + cell_text(typed_value(v));
        next.push_back(q);
      }
    points = next;
  }
  // Check every design before any DEM time is spent: a typo in the 9th value must not waste 8 runs.
  std::vector<std::string> problems;
  // The file is read once; every design is its typed values on top of it.
  const study::SpecSource source = load_config_source(o.config, o.overrides);
  for (Point& p : points) {
    try {
      p.config = study::read_spec_with(source, p.values, "--grid");
    } catch (const core::InputError& e) {
      for (const auto& x : e.problems()) problems.push_back("design [" + p.label + "]: " + x);
    }
  }
  if (!problems.empty()) throw core::InputError(problems);
  core::check_output_path("--csv", o.csv_path, {".csv"});
  core::check_output_path("--json", o.json_path, {".json"});
  // Each design's run length and time step, before the first of them runs.
  std::vector<std::string> plan_problems;
  for (const Point& p : points) {
    try {
      if (study::layout_problems(p.config).empty()) study::check_run_plan(p.config);
      study::check_stop_targets_reachable(p.config);
    } catch (const core::InputError& e) {
      for (const auto& x : e.problems()) plan_problems.push_back("design [" + p.label + "]: " + x);
    }
  }
  if (!plan_problems.empty()) throw core::InputError(plan_problems);
  // ranks 1..K-1 of an MPI sweep simulate; rank 0 alone owns the archive and prints
  if (o.executor == "mpi" && opt::mpi::rank() > 0) return opt::mpi::serve(study::sweep_evaluator(points));
  const std::string archive_path =
      o.archive_path.empty() ? std::filesystem::path(o.config).stem().string() + ".sweep.db" : o.archive_path;
  core::check_output_path("--archive", archive_path, {});

  // What makes stored results comparable, checked key by key on --resume: the resolved config with the fixed
  // overrides (the archive's identity, as optimize stores it) and the swept keys (not their values: a grown grid
  // resumes, running only its new designs).
  std::string definition = "liftopt sweep\n";
  for (const Axis& a : axes) definition += "--grid " + a.key + "\n";
  opt::ArchiveOptions ao;
  ao.resume = o.resume;
  ao.overwrite = o.overwrite;
  ao.allow_version_change = o.allow_version_change;
  ao.variables = {"design_hash"};
  ao.identity = study::evaluation_identity(study::read_spec(source));
  ao.identity["evaluator.kind"] = "\"DEM sweep\"";
  study::SweepArchive archive(archive_path, definition, ao);

  const std::vector<std::size_t> todo = study::restore_or_check(points, archive);
  const std::size_t stored = static_cast<std::size_t>(std::count_if(points.begin(), points.end(), [](const Point& p) { return p.from_archive; }));
  const int jobs = std::max(1, std::min<int>(o.jobs, static_cast<int>(todo.size())));
  // Each line goes to stderr in one write: std::cerr is unbuffered, so a line written in pieces can be split
  // by the table on stdout where both end up in one stream (mpirun forwards them on separate channels).
  std::ostringstream head;
  head << "liftopt sweep: " << core::counted(static_cast<long long>(points.size()), "design", "designs");
  if (stored > 0) head << " (" << stored << " already in " << archive_path << ")";
  head << ", " << todo.size() << " to simulate, " << (o.executor == "mpi" ? "one per MPI worker rank" : std::to_string(jobs) + " at a time")
       << "; archive " << archive_path << "\n";
  std::cerr << head.str();
  std::size_t finished = 0;
  for (const Point& p : points)
    if (p.done) std::cerr << progress_line(++finished, points.size(), p) + (p.from_archive ? " (stored)" : "") + "\n";
  study::simulate_points(points, todo, archive, jobs,
                         [&](const Point& p) { std::cerr << progress_line(++finished, points.size(), p) + "\n"; },
                         o.executor == "mpi" ? study::MakeExecutor([](const opt::Evaluator&) { return opt::mpi::make_executor(); })
                                             : study::MakeExecutor());

  // The table as seed 000 Figure 4 lays it out: one column per design, a row per objective (nullptr: the regime).
  const auto number = [](const nlohmann::json& j, std::string_view key) {
    const auto it = j.find(key);
    return it != j.end() && it->is_number() ? it->get<double>() : NAN;
  };
  // a grinding objective only where some design ground an ore (a config without [ore] has none; the CSV keeps
  // its fixed columns)
  std::vector<const objectives::ObjectiveInfo*> rows;
  for (const objectives::ObjectiveInfo& k : objectives::objective_table())
    if (!k.needs_ore || std::any_of(points.begin(), points.end(), [&](const Point& p) {
          return p.status == opt::Status::ok && std::isfinite(number(p.result, k.json_key));
        }))
      rows.push_back(&k);
  rows.push_back(nullptr);
  const auto row_name = [](const objectives::ObjectiveInfo* k) {
    return k ? std::string(k->label) + " [" + std::string(k->unit) + "]" : std::string("regime");
  };
  const auto cell = [&](const Point& p, const objectives::ObjectiveInfo* k) -> std::string {
    if (p.status != opt::Status::ok) return opt::status_name(p.status);
    if (!k) return p.result.value("regime", std::string("?"));
    return core::format_estimate(number(p.result, k->json_key), number(p.result, k->json_stderr_key), k->table_digits);
  };
  std::size_t w0 = 26, w = 14;
  for (const Point& p : points) w = std::max(w, core::display_columns(p.label) + 2);
  for (const Point& p : points)
    for (const auto* r : rows) w = std::max(w, core::display_columns(cell(p, r)) + 2);
  // Runs of under two whole measured revolutions have no standard errors (study/evaluation.cpp says so for one
  // run): the heading claims ± only where some design has one.
  const bool any_stderr = std::any_of(points.begin(), points.end(), [&](const Point& p) {
    return p.status == opt::Status::ok && std::isfinite(number(p.result, "net_power_stderr_W"));
  });
  std::ostringstream os;
  os << "\nliftopt sweep " << o.config
     << (any_stderr ? std::string(" (± one standard error over revolutions)") : " (" + std::string(study::no_standard_errors) + ")") << "\n";
  // each line padded column by column, its trailing blanks dropped
  const auto line = [&](const std::string& first, const std::function<std::string(const Point&)>& text) {
    std::string l = pad(first, w0);
    for (const Point& p : points) l += pad(text(p), w);
    os << l.substr(0, l.find_last_not_of(' ') + 1) << "\n";
  };
  line("design", [](const Point& p) { return p.label; });
  for (const auto* r : rows) line(row_name(r), [&](const Point& p) { return cell(p, r); });
  std::cout << os.str();

  std::ostringstream csv;
  for (const Axis& a : axes) csv << a.key << ',';
  csv << "status,";
  for (const objectives::ObjectiveInfo& k : objectives::objective_table()) csv << k.json_key << ',' << k.json_stderr_key << ',';
  csv << "regime,wall_seconds,error\n";
  nlohmann::ordered_json all = nlohmann::ordered_json::array();
  for (const Point& p : points) {
    for (const Axis& a : axes) csv << cell_text(p.design[a.key]) << ',';
    csv << opt::status_name(p.status) << ',';
    // design and status first: what a reader looks for, before the evaluation's own keys
    nlohmann::ordered_json entry;
    entry["design"] = p.design;
    entry["status"] = opt::status_name(p.status);
    if (p.status == opt::Status::ok) {
      for (const objectives::ObjectiveInfo& k : objectives::objective_table())
        for (const std::string_view key : {k.json_key, k.json_stderr_key}) {
          const double x = number(p.result, key);
          if (std::isfinite(x)) csv << core::format_full(x);
          csv << ',';
        }
      csv << p.result.value("regime", std::string()) << ',' << core::format_full(number(p.result, "wall_seconds")) << ",\n";
      for (auto it = p.result.begin(); it != p.result.end(); ++it) entry[it.key()] = *it;
    } else {
      std::string err = p.error;
      std::replace(err.begin(), err.end(), '"', '\'');
      std::replace(err.begin(), err.end(), '\n', ' ');
      // empty objective and regime fields, so wall_seconds and error stay in their columns
      for (std::size_t k = 0; k < objectives::objective_table().size(); ++k) csv << ",,";
      csv << ',' << core::format_full(p.wall_s) << ",\"" << err << "\"\n";
      entry["error"] = p.error;
    }
    all.push_back(entry);
  }
  if (!o.csv_path.empty()) core::write_file_atomically(o.csv_path, csv.str());
  if (!o.json_path.empty()) core::write_file_atomically(o.json_path, all.dump(2) + "\n");
  const bool any_failed = std::any_of(points.begin(), points.end(), [](const Point& p) { return p.status != opt::Status::ok; });
  return any_failed ? 3 : 0;
}

}  // namespace liftopt::app
