#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <unordered_map>

#include "app/commands.hpp"
#include "app/config.hpp"
#include "study/identity.hpp"
#include "study/evaluation.hpp"
#include "study/read_spec.hpp"
#include "study/mill_search.hpp"
#include "study/search_problem.hpp"
#include "study/search_space.hpp"
#include "core/files.hpp"
#include "core/text.hpp"
#include "app/plot.hpp"
#include "core/error.hpp"
#include "objectives/objective_table.hpp"
#include "optimizer/search.hpp"
#include "optimizer/mpi_executor.hpp"
#include "optimizer/test_problems.hpp"

namespace liftopt::app {
namespace {

namespace opt = liftopt::optimizer;

/// An objective of the search as named in the archive ("net_power:min") and as people read it.
using Objective = study::SearchObjective;
using study::objective_from_archive_name;

/// A human-readable value of variable i in design d ("-" when inactive).
std::string design_cell(const std::vector<std::string>& labels_json_keys, const nlohmann::json& design, std::size_t i) {
  const auto it = design.find(labels_json_keys[i]);
  if (it == design.end()) return "-";
  if (it->is_string()) return study::choice_label(it->get<std::string>());
  if (it->is_number()) return core::format_number(it->get<double>(), 4);
  return it->dump();
}

/// Variable i of a design for pareto.csv: full precision (shortest text that reads back to the same double), the
/// bare choice, and an empty field when the variable is inactive in that design (so a column reads as numbers).
std::string csv_cell(const std::vector<std::string>& keys, const nlohmann::json& design, std::size_t i) {
  const auto it = design.find(keys[i]);
  if (it == design.end()) return "";
  if (it->is_string()) return study::choice_label(it->get<std::string>());
  if (it->is_number_float()) return nlohmann::json(it->get<double>()).dump();  // shortest round-trip text
  return it->dump();  // an integer as it is ("4", not "4.0")
}

/// A number for pareto.csv at full precision: the shortest text that reads back to the same double; empty when
/// unknown (NaN).
std::string csv_number(double x) { return std::isfinite(x) ? nlohmann::json(x).dump() : ""; }

/// Prints the front, writes CSV / JSON / plot. `values` are the minimised values the front was chosen on.
/// `levels`: the fidelity level names of a multi-fidelity search (empty: single fidelity); then only the rows of the
/// full (last) level are counted and drawn, unless `all_levels`, which also lists every ok row with its level.
void report_front(const std::string& title, const std::vector<Objective>& objectives, const std::vector<std::string>& variables,
                  const std::vector<opt::EvaluationRecord>& records, const std::vector<std::size_t>& front, double hypervolume,
                  const std::vector<double>& reference, const std::string& csv_path, const std::string& json_path,
                  const std::string& plot_path, const std::vector<std::string>& levels = {}, bool all_levels = false) {
  const bool multi = levels.size() >= 2;
  auto reported = [&](const opt::EvaluationRecord& r) { return !multi || all_levels || r.level == levels.back(); };
  std::vector<std::size_t> sorted = front;
  std::sort(sorted.begin(), sorted.end(), [&](std::size_t a, std::size_t b) {
    return objectives[0].reported(records[a].means[0]) < objectives[0].reported(records[b].means[0]);
  });
  const std::vector<std::size_t> front_sorted = sorted;
  int ok = 0, ok_full = 0;
  for (const auto& r : records) {
    ok += r.status == opt::Status::ok;
    ok_full += r.status == opt::Status::ok && (!multi || r.level == levels.back());
  }
  std::ostringstream os;
  os << title << ": Pareto front of " << ok_full << " successful " << (multi ? "full-fidelity (" + levels.back() + ") " : "")
     << (ok_full == 1 ? "evaluation (" : "evaluations (") << sorted.size() << " on the front, " << ok_full - static_cast<int>(sorted.size()) << " dominated), sorted by "
     << objectives[0].name << "; ± one standard error\n";
  if (multi && !all_levels)
    os << "  " << core::counted(ok - ok_full, "successful evaluation", "successful evaluations") << " at the lower fidelity levels "
       << (ok - ok_full == 1 ? "is" : "are") << " left out (--all-levels lists them)\n";
  if (multi && all_levels) {
    // every ok row, each with its level, the front rows marked; sorted like the front
    sorted.clear();
    for (std::size_t i = 0; i < records.size(); ++i)
      if (records[i].status == opt::Status::ok) sorted.push_back(i);
    std::sort(sorted.begin(), sorted.end(), [&](std::size_t a, std::size_t b) {
      return objectives[0].reported(records[a].means[0]) < objectives[0].reported(records[b].means[0]);
    });
    os << "  all " << ok << " successful evaluations at every level, the front's marked *:\n";
  }
  std::vector<std::size_t> width;
  std::vector<std::string> header = {"id"};
  if (multi) header.push_back("level");
  for (const auto& v : variables) header.push_back(v.rfind("lifters.", 0) == 0 ? v.substr(8) : v);
  for (const auto& o : objectives) header.push_back(o.name + " [" + o.unit + "]");
  std::vector<std::vector<std::string>> rows;
  for (std::size_t i : sorted) {
    const auto& r = records[i];
    const nlohmann::json design = nlohmann::json::parse(r.design_json.empty() ? "{}" : r.design_json, nullptr, false);
    const bool on = std::find(front.begin(), front.end(), i) != front.end();
    std::vector<std::string> row = {std::to_string(r.id) + (multi && all_levels && on ? "*" : "")};
    if (multi) row.push_back(r.level.empty() ? "-" : r.level);
    for (std::size_t k = 0; k < variables.size(); ++k) row.push_back(design.is_object() ? design_cell(variables, design, k) : "?");
    for (std::size_t k = 0; k < objectives.size(); ++k)
      row.push_back(core::format_estimate(objectives[k].reported(r.means[k]), k < r.stderrs.size() ? r.stderrs[k] : NAN, 4));
    rows.push_back(row);
  }
  // widths in terminal columns, not bytes ("±" is two bytes, one column), so the columns line up
  for (std::size_t k = 0; k < header.size(); ++k) {
    std::size_t w = core::display_columns(header[k]);
    for (const auto& row : rows) w = std::max(w, core::display_columns(row[k]));
    width.push_back(w + 2);
  }
  // each line padded column by column, its trailing blanks dropped
  const auto table_line = [&](const std::vector<std::string>& cells) {
    std::string l = "  ";
    for (std::size_t k = 0; k < cells.size(); ++k) {
      l += cells[k];
      if (k + 1 < cells.size()) l += std::string(width[k] - core::display_columns(cells[k]), ' ');
    }
    return l.substr(0, l.find_last_not_of(' ') + 1) + "\n";
  };
  os << table_line(header);
  for (const auto& row : rows) os << table_line(row);
  os << "  hypervolume " << core::format_number(hypervolume, 6) << " (of the minimised objectives";
  for (const auto& o : objectives) os << (o.maximize ? ", -" : ", ") << o.name;
  os << "; reference point";
  for (double x : reference) os << " " << core::format_number(x, 4);
  os << ")\n";
  std::cout << os.str();

  if (!csv_path.empty()) {
    std::ostringstream csv;
    csv << "id,status" << (multi ? ",level" : "");
    for (const auto& v : variables) csv << ',' << v;
    for (const auto& o : objectives) csv << ',' << o.name << ',' << o.name << "_stderr";
    csv << ",on_front,wall_s,error\n";
    for (std::size_t i = 0; i < records.size(); ++i) {
      const auto& r = records[i];
      const nlohmann::json design = nlohmann::json::parse(r.design_json.empty() ? "{}" : r.design_json, nullptr, false);
      csv << r.id << ',' << opt::status_name(r.status);
      if (multi) csv << ',' << r.level;
      for (std::size_t k = 0; k < variables.size(); ++k) csv << ',' << (design.is_object() ? csv_cell(variables, design, k) : "");
      for (std::size_t k = 0; k < objectives.size(); ++k) {
        if (r.status == opt::Status::ok)
          csv << ',' << csv_number(objectives[k].reported(r.means[k])) << ',' << csv_number(k < r.stderrs.size() ? r.stderrs[k] : NAN);
        else csv << ",,";
      }
      std::string err = r.error;
      std::replace(err.begin(), err.end(), '"', '\'');
      std::replace(err.begin(), err.end(), '\n', ' ');
      csv << ',' << (std::find(front.begin(), front.end(), i) != front.end() ? 1 : 0) << ',' << csv_number(r.wall_s) << ",\"" << err << "\"\n";
    }
    core::write_file_atomically(csv_path, csv.str());
  }
  if (!json_path.empty()) {
    nlohmann::json j;
    j["hypervolume"] = hypervolume;
    j["reference_point"] = reference;
    j["evaluations"] = records.size();
    j["ok"] = ok;
    if (multi) {
      j["fidelity_levels"] = levels;
      j["ok_full_fidelity"] = ok_full;
    }
    nlohmann::json f = nlohmann::json::array();
    for (std::size_t i : front_sorted) {
      const auto& r = records[i];
      nlohmann::json e;
      e["id"] = r.id;
      if (multi) e["level"] = r.level;
      e["design"] = nlohmann::json::parse(r.design_json.empty() ? "{}" : r.design_json, nullptr, false);
      for (std::size_t k = 0; k < objectives.size(); ++k)
        e["objectives"][objectives[k].name] = {{"mean", objectives[k].reported(r.means[k])},
                                                {"stderr", k < r.stderrs.size() && std::isfinite(r.stderrs[k]) ? nlohmann::json(r.stderrs[k]) : nlohmann::json(nullptr)},
                                                {"unit", objectives[k].unit}, {"direction", objectives[k].maximize ? "max" : "min"}};
      f.push_back(e);
    }
    j["front"] = f;
    core::write_file_atomically(json_path, j.dump(2) + "\n");
  }
  if (!plot_path.empty() && objectives.size() >= 2) {
    ScatterData d;
    d.title = title;
    for (const auto& o : objectives) d.axis_labels.push_back(o.label());
    for (std::size_t i = 0; i < records.size(); ++i) {
      if (records[i].status != opt::Status::ok || !reported(records[i])) continue;
      std::vector<double> p;
      for (std::size_t k = 0; k < objectives.size(); ++k) p.push_back(objectives[k].reported(records[i].means[k]));
      d.points.push_back(p);
      d.on_front.push_back(std::find(front.begin(), front.end(), i) != front.end());
    }
    write_scatter_plot(plot_path, d);
  }
  if (!csv_path.empty()) std::cout << "  wrote " << csv_path << "\n";
  if (!json_path.empty()) std::cout << "  wrote " << json_path << "\n";
  if (!plot_path.empty() && objectives.size() >= 2) std::cout << "  wrote " << plot_path << "\n";
}

/// The outputs of optimize and pareto, checked before the search (or before the first file is written).
void check_front_outputs(const std::string& csv_path, const std::string& json_path, const std::string& plot_path) {
  core::check_output_path("--csv", csv_path, {".csv"});
  core::check_output_path("--json", json_path, {".json"});
  core::check_output_path("--plot", plot_path, {".svg", ".png"});
}

int run_test_problem(const OptimizeOptions& o) {
  core::check_output_path("--json", o.json_path, {".json"});
  core::check_output_path("--archive", o.archive_path, {});  // empty: the archive stays in memory
  opt::TestRunOptions t;
  t.problem = o.problem;
  t.budget = o.budget > 0 ? o.budget : 100;
  t.seed = o.seed;
  t.noise_fraction = o.noise_fraction;
  t.batch_q = std::max(1, o.batch);
  t.jobs = o.jobs;
  t.initial_designs = o.initial_designs;
  t.archive_path = o.archive_path;
  t.resume = o.resume;
  t.search.overwrite = o.overwrite;
  t.search.allow_version_change = o.allow_version_change;
  if (o.executor == "mpi") {
    if (opt::mpi::rank() > 0) return opt::mpi::serve(opt::test_problem_evaluator(opt::test_problem(o.problem), o.noise_fraction));
    t.search.make_executor = [](const opt::LevelEvaluator&, std::size_t) { return opt::mpi::make_executor(); };
  }
  const opt::TestRunResult r = opt::run_test_problem(t);
  std::cout << "liftopt optimize --problem " << o.problem << ": " << r.evaluations << " evaluations, seed " << o.seed
            << ", noise " << core::format_general(o.noise_fraction, 6) << " of the front range\n"
            << "  hypervolume " << core::format_number(r.hypervolume, 6) << " (true front " << core::format_number(opt::test_problem(o.problem).true_hypervolume, 6)
            << "), ratio " << core::format_number(r.hypervolume_ratio, 4) << ", wall time " << core::format_number(r.wall_seconds, 3) << " s\n";
  if (!o.json_path.empty()) {
    nlohmann::json j{{"problem", o.problem}, {"seed", o.seed}, {"budget", t.budget}, {"noise_fraction", o.noise_fraction},
                     {"hypervolume", r.hypervolume}, {"hypervolume_ratio", r.hypervolume_ratio},
                     {"evaluations", r.evaluations}, {"wall_seconds", r.wall_seconds}};
    core::write_file_atomically(o.json_path, j.dump(2) + "\n");
  }
  return 0;
}

}  // namespace

int run_optimize(const OptimizeOptions& o) {
  if (!o.problem.empty()) {
    if (!o.config.empty()) throw core::InputError("optimize: give either a CONFIG or --problem, not both");
    return run_test_problem(o);
  }
  if (o.config.empty()) throw core::InputError("optimize: a CONFIG (or --problem zdt1|zdt2|zdt3|dtlz2) is required");
  // The file is read once; every design is its typed settings on top of it.
  study::SpecSource source = load_config_source(o.config, o.overrides);
  if (!o.evaluator_command.empty())
    study::set_value(source, "search.evaluator.command", study::Node::text(o.evaluator_command), "--evaluator-command " + o.evaluator_command);
  // a mill (DEM or an outside command) or a problem of the user's own (study/search_problem.hpp)
  const study::SearchProblem search = study::read_search_problem(std::make_shared<const study::SpecSource>(std::move(source)));
  if (opt::mpi::rank() == 0)
    for (const auto& w : search.warnings) std::cerr << "liftopt: " << w << '\n';
  check_front_outputs(o.csv_path, o.json_path, o.plot_path);
  const std::vector<Objective>& objectives = search.objectives;
  const opt::SearchSpec& spec = search.spec;

  opt::SearchOptions so;
  so.budget = o.budget > 0 ? o.budget : search.budget;
  so.batch_q = o.batch > 0 ? o.batch : search.batch;
  so.jobs = o.jobs;
  so.initial_designs = o.initial_designs > 0 ? o.initial_designs : search.initial_designs;
  so.seed = o.seed;
  so.archive_path = o.archive_path.empty() ? std::filesystem::path(o.config).stem().string() + ".search.db" : o.archive_path;
  core::check_output_path("--archive", so.archive_path, {});  // before the archive's lock file is made
  so.resume = o.resume;
  so.overwrite = o.overwrite;
  so.allow_version_change = o.allow_version_change;
  so.executor = opt::ExecutorKind::processes;
  so.identity = search.identity;
  so.reference_point = search.reference_point;
  so.levels = search.levels;
  so.fidelity_rule = search.fidelity_rule;
  so.cheap_cpu_share_max = search.cheap_cpu_share_max;
  so.cpu_budget_s = o.cpu_budget_s;
  if (auto p = so.problems(); !p.empty()) throw core::InputError(p);
  const bool multi = so.levels.size() >= 2;

  // a multi-fidelity search's evaluator takes the level; the MPI job message carries it to the worker ranks
  const opt::LevelEvaluator evaluator = multi ? search.level_evaluator(study::threads_per_job(o.jobs))
                                              : opt::at_any_level(search.evaluator(study::threads_per_job(o.jobs), so.archive_path));
  if (o.executor == "mpi") {  // ranks 1..K-1 evaluate; rank 0 alone searches, owns the archive and prints
    if (opt::mpi::rank() > 0) return opt::mpi::serve(evaluator);
    so.make_executor = [](const opt::LevelEvaluator&, std::size_t) { return opt::mpi::make_executor(); };
  }

  std::cout << "liftopt optimize " << o.config << ": " << spec.space.size() << " design variables, "
            << objectives.size() << " objectives, budget "
            << (search.command.empty() ? core::counted(so.budget, "DEM run", "DEM runs") : core::counted(so.budget, "evaluation", "evaluations")) << " ("
            << so.initial_designs << " space-filling first), batches of " << so.batch_q << ", "
            << (o.executor == "mpi" ? "one per MPI worker rank" : std::to_string(o.jobs) + " at a time") << "\n"
            << "  archive " << so.archive_path << (!std::filesystem::exists(so.archive_path) ? " (new)" : o.resume ? " (resumed)" : o.overwrite ? " (replaced)" : "") << "\n";
  if (!search.command.empty())
    std::cout << "  evaluator: " << search.command << "\n  work folders " << search.work_root(so.archive_path) << "/NNNN-SEED\n";
  if (multi) {
    std::cout << "  multi-fidelity: levels";
    for (std::size_t l = 0; l < so.levels.size(); ++l) std::cout << (l ? ", " : " ") << so.levels[l];
    const int nested = opt::initial_high_design_count(spec.space, so);
    std::cout << " (cheapest first; only " << so.levels.back() << " rows are reported); "
              << (nested == 1 ? std::string("the first space-filling design") : "the first " + std::to_string(nested) + " space-filling designs")
              << " also at every higher level; "
              << (so.fidelity_rule == opt::FidelityRule::design_then_level
                      ? "each design by the full level's acquisition, run at the cheapest level still uncertain there"
                      : "design and level by augmented expected improvement")
              << "; the cheaper levels take at most " << core::format_number(100 * so.cheap_cpu_share_max, 3) << " % of the CPU seconds; each level's "
              << "cost is its measured mean wall time per run\n";
  }
  if (so.cpu_budget_s > 0)
    std::cout << "  CPU budget " << core::format_number(so.cpu_budget_s, 6) << " s (the evaluations' wall times added up, earlier "
              << "sessions included)\n";
  // a resume's reservations of ask (how many run first, how many are live) are one note of the search itself,
  // which alone knows which of them it ends without running
  so.progress = [&](const opt::Progress& p) {
    if (!p.record) {
      if (!p.note.empty()) std::cout << "  " << p.note << std::endl;
      return;
    }
    const auto& r = *p.record;
    std::ostringstream line;
    line << "  [" << p.finished << "/" << p.budget << "] ";
    const nlohmann::json design = nlohmann::json::parse(r.design_json.empty() ? "{}" : r.design_json, nullptr, false);
    if (design.is_object())
      for (auto it = design.begin(); it != design.end(); ++it)
        line << (it.key().rfind("lifters.", 0) == 0 ? it.key().substr(8) : it.key()) << "="
             << (it->is_string() ? study::choice_label(it->get<std::string>()) : it->is_number() ? core::format_number(it->get<double>(), 4) : it->dump()) << " ";
    if (r.status == opt::Status::ok) {
      line << "->";
      for (std::size_t k = 0; k < objectives.size(); ++k)
        line << " " << objectives[k].name << " " << core::format_estimate(objectives[k].reported(r.means[k]), r.stderrs[k], 3) << " " << objectives[k].unit;
    } else {
      line << "-> " << opt::status_name(r.status) << ": " << r.error.substr(0, 160);
    }
    // a volume in the product of the objectives' units, which have no one name: said in the final line's words
    line << " | hypervolume " << core::format_number(p.hypervolume, 4) << " (of the minimised objectives, in their units), "
         << core::format_number(r.wall_s, 3) << " s";
    if (multi) {
      line << " at " << (r.level.empty() ? "-" : r.level) << "; CPU";
      for (std::size_t l = 0; l < p.level_cpu_s.size() && l < so.levels.size(); ++l)
        line << (l ? ", " : " ") << so.levels[l] << " " << core::format_number(p.level_cpu_s[l], 4) << " s";
    } else if (so.cpu_budget_s > 0) {
      line << "; CPU " << core::format_number(p.cpu_s, 4) << " s";
    }
    line << ", about " << core::format_number(p.remaining_s / 60, 2) << " min left";
    std::cout << line.str() << std::endl;
  };

  const opt::SearchResult result = opt::run_search(spec, evaluator, so);
  std::cout << "  " << result.ok << " ok, " << result.failed << " failed, " << result.invalid << " invalid (not simulated) in "
            << core::format_duration(result.wall_s) << (result.exhausted ? "; stopped: no new valid design left" : "") << "\n";
  if (multi) {
    const auto cpu = opt::level_cpu_seconds(result.evaluations, so.levels);
    std::vector<int> runs(so.levels.size(), 0);
    for (const auto& r : result.evaluations)
      if (const int l = opt::level_index(so.levels, r); l >= 0 && r.status != opt::Status::invalid) ++runs[static_cast<std::size_t>(l)];
    std::cout << "  runs and CPU per level:";
    for (std::size_t l = 0; l < so.levels.size(); ++l)
      std::cout << (l ? ";" : "") << " " << so.levels[l] << " " << core::counted(runs[l], "run", "runs") << ", " << core::format_number(cpu[l], 4) << " s";
    std::cout << "\n";
  }
  std::cout << "\n";  // the front apart from the progress lines above
  report_front("liftopt optimize " + o.config, objectives, search.variable_keys, result.evaluations, result.pareto, result.hypervolume,
               result.reference_point, o.csv_path, o.json_path, o.plot_path, so.levels);
  if (result.observed_hypervolume != result.hypervolume)
    std::cout << "  the front above is chosen on the GP posterior means (the objectives are noisy); on the observed means, as "
                 "`liftopt pareto` reports it, the hypervolume is "
              << core::format_number(result.observed_hypervolume, 6) << "\n";
  return 0;
}

int run_pareto(const ParetoOptions& o) {
  check_front_outputs(o.csv_path, o.json_path, o.plot_path);
  const opt::ArchiveContents a = opt::read_archive(o.archive_path);
  if (a.objectives.empty())
    throw core::InputError(o.archive_path + ": the archive stores no objectives (a sweep's archive: its table is sweep's "
                           "--csv and --json), so it has no Pareto front");
  std::vector<Objective> objectives;
  for (const auto& n : a.objectives) objectives.push_back(objective_from_archive_name(n));
  // the built-in test problems' objectives (ZDT, DTLZ) are pure numbers: "-", as every table writes a unitless figure
  if (const auto k = a.identity.find("evaluator.kind"); k != a.identity.end() && k->second == "\"test problem\"")
    for (Objective& ob : objectives) ob.unit = "-";
  // The stored front is recomputed from the observed means of the ok evaluations (optimize itself may have
  // chosen it on GP posterior means when the objectives are noisy).
  std::vector<std::size_t> ok_index;
  std::vector<opt::Point> values;
  // a multi-fidelity archive's front is of its full (last) level: the cheaper levels' values are biased estimates
  const bool multi = a.levels.size() >= 2;
  for (std::size_t i = 0; i < a.evaluations.size(); ++i)
    if (a.evaluations[i].status == opt::Status::ok && (!multi || a.evaluations[i].level == a.levels.back())) {
      ok_index.push_back(i);
      values.push_back(a.evaluations[i].means);
    }
  if (values.empty())
    throw core::InputError(o.archive_path + ": the archive holds no successful " + (multi ? "full-fidelity (" + a.levels.back() + ") " : "") +
                           "evaluation yet");
  std::vector<std::size_t> front;
  for (std::size_t k : opt::pareto_front(values)) front.push_back(ok_index[k]);
  // the reference point the search fixed and stored (opt::SearchOptions::reference_point), or, for a search
  // stopped before its initial design was in, the rule optimize itself applies then
  const std::vector<double> reference =
      a.reference_point.empty() ? opt::automatic_reference_point(values, objectives.size()) : a.reference_point;
  std::vector<opt::Point> front_values;
  for (std::size_t i : front) front_values.push_back(a.evaluations[i].means);
  const double hv = opt::hypervolume(front_values, reference);
  report_front("liftopt pareto " + o.archive_path, objectives, a.variables, a.evaluations, front, hv, reference, o.csv_path,
               o.json_path, o.plot_path, a.levels, o.all_levels);
  return 0;
}

}  // namespace liftopt::app
