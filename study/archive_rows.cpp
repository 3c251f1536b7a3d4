#include "study/archive_rows.hpp"

#include <algorithm>
#include <cmath>

#include "objectives/objective_table.hpp"
#include "study/search_space.hpp"

namespace liftopt::study {
namespace {

using json = nlohmann::ordered_json;
namespace opt = liftopt::optimizer;

json number(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }

/// A stored design ({"name": value, ...}); an unreadable one counts as empty (read_archive refuses such rows).
json design_of(const opt::EvaluationRecord& r) {
  json d = json::parse(r.design_json.empty() ? "{}" : r.design_json, nullptr, false);
  return d.is_object() ? d : json::object();
}

/// A design value as people read it: a choice without the quotes its typed form carries.
json design_value(const json& v) { return v.is_string() ? json(choice_label(v.get<std::string>())) : v; }

}  // namespace

ArchivedObjective archived_objective(const std::string& archive_name) {
  ArchivedObjective o;
  static_cast<SearchObjective&>(o) = objective_from_archive_name(archive_name);
  if (const objectives::ObjectiveInfo* k = objectives::find_objective(o.name)) {
    o.mean_key = k->json_key;
    o.stderr_key = k->json_stderr_key;
  } else {
    // a test problem's objective, or one of another liftopt version: no unit known
    o.mean_key = o.name;
    o.stderr_key = o.name + "_stderr";
  }
  return o;
}

json archive_rows(const opt::ArchiveContents& a) {
  std::vector<json> designs, results;
  for (const opt::EvaluationRecord& r : a.evaluations) {
    designs.push_back(design_of(r));
    json extra = json::parse(r.extra_json.empty() ? "{}" : r.extra_json, nullptr, false);
    results.push_back(extra.is_object() ? extra : json::object());
  }
  auto set_anywhere = [&](const std::string& key) {
    return std::any_of(designs.begin(), designs.end(), [&](const json& d) { return d.contains(key); });
  };
  std::vector<std::string> design_keys;
  for (const std::string& v : a.variables)
    if (set_anywhere(v)) design_keys.push_back(v);
  for (const json& d : designs)
    for (const auto& [k, v] : d.items())
      if (std::find(design_keys.begin(), design_keys.end(), k) == design_keys.end()) design_keys.push_back(k);

  std::vector<ArchivedObjective> objectives;
  for (const std::string& n : a.objectives) objectives.push_back(archived_objective(n));
  // the other figures of a mill evaluation, where its stored result has them (the evaluation JSON's keys)
  std::vector<const objectives::ObjectiveInfo*> figures;
  for (const objectives::ObjectiveInfo& k : objectives::objective_table()) {
    const bool taken = std::any_of(objectives.begin(), objectives.end(), [&](const ArchivedObjective& o) { return o.mean_key == k.json_key; });
    const bool held = std::any_of(results.begin(), results.end(), [&](const json& x) {
      const auto it = x.find(std::string(k.json_key));
      return it != x.end() && it->is_number();
    });
    if (!taken && held) figures.push_back(&k);
  }

  json rows = json::array();
  for (std::size_t i = 0; i < a.evaluations.size(); ++i) {
    const opt::EvaluationRecord& r = a.evaluations[i];
    const bool ok = r.status == opt::Status::ok;
    json row;
    row["id"] = r.id;
    row["status"] = opt::status_name(r.status);
    for (const std::string& k : design_keys) {
      const auto it = designs[i].find(k);
      row[k] = it == designs[i].end() ? json(nullptr) : design_value(*it);
    }
    for (std::size_t k = 0; k < objectives.size(); ++k) {
      row[objectives[k].mean_key] = ok && k < r.means.size() ? number(objectives[k].reported(r.means[k])) : json(nullptr);
      row[objectives[k].stderr_key] = ok && k < r.stderrs.size() ? number(r.stderrs[k]) : json(nullptr);
    }
    for (const objectives::ObjectiveInfo* k : figures)
      for (const std::string_view key : {k->json_key, k->json_stderr_key}) {
        const auto it = results[i].find(std::string(key));
        row[std::string(key)] = ok && it != results[i].end() && it->is_number() ? *it : json(nullptr);
      }
    row["wall_s"] = number(r.wall_s);
    row["seed"] = r.seed;
    row["version"] = r.version;
    row["error"] = r.error.empty() ? json(nullptr) : json(r.error);
    rows.push_back(row);
  }
  return rows;
}

json archive_summary(const std::string& path, const opt::ArchiveContents& a) {
  json j;
  j["path"] = path;
  j["definition"] = a.definition;
  json objectives = json::array();
  for (const std::string& n : a.objectives) {
    const ArchivedObjective o = archived_objective(n);
    objectives.push_back({{"name", o.name}, {"direction", o.maximize ? "max" : "min"}, {"unit", o.unit}, {"archive_name", n},
                          {"mean_key", o.mean_key}, {"stderr_key", o.stderr_key}});
  }
  j["objectives"] = objectives;
  j["variables"] = a.variables;
  json identity = json::object();
  for (const auto& [k, v] : a.identity) {
    json value = json::parse(v, nullptr, false);
    identity[k] = value.is_discarded() ? json(v) : value;
  }
  j["identity"] = identity;
  j["reference_point"] = a.reference_point;
  j["evaluations"] = a.evaluations.size();
  j["ok"] = std::count_if(a.evaluations.begin(), a.evaluations.end(), [](const opt::EvaluationRecord& r) { return r.status == opt::Status::ok; });
  return j;
}

}  // namespace liftopt::study
