#include "study/search_space.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "dem/estimate.hpp"
#include "objectives/mill_objectives.hpp"
#include "objectives/objective_table.hpp"
#include "study/evaluation.hpp"
#include "study/identity.hpp"
#include "study/keys.hpp"
#include "study/read_spec.hpp"

namespace liftopt::study {

namespace opt = liftopt::optimizer;

std::string choice_label(const std::string& s) {
  const bool quoted = s.size() >= 2 && s.front() == s.back() && (s.front() == '"' || s.front() == '\'');
  return quoted ? s.substr(1, s.size() - 2) : s;
}

namespace {

opt::Domain domain_of(const SearchVariable& v) {
  if (v.kind == SearchVariable::Kind::continuous) return opt::Continuous{v.min, v.max};
  if (v.kind == SearchVariable::Kind::integer) return opt::Integer{static_cast<long>(v.min), static_cast<long>(v.max)};
  // the labels people and the archive see are the bare choices ("rectangular"); design_values turns an index
  // back into the typed value of v.choice_values
  std::vector<std::string> labels;
  for (const auto& ch : v.choices) labels.push_back(choice_label(ch));
  return opt::Categorical{labels};
}

}  // namespace

MillSpace mill_space(const MillSpec& c, const std::function<std::string(const opt::Design&)>& constraint) {
  std::vector<SearchVariable> vars = c.search.variables;
  if (vars.empty())
    throw core::InputError(c.path + ": [search]: no design variables (add e.g. \"lifters.count\" = { min = 0, max = 8 })");
  // A lifter row's keys share its prefix: "lifters." for the single table, "lifters.NAME." for a [[lifters]] row;
  // each row's count and profile condition that row's other keys.
  auto row_prefix = [](const std::string& key) -> std::string {
    if (key.rfind("lifters.", 0) != 0) return "";
    return key.substr(0, key.rfind('.') + 1);
  };
  auto field = [](const std::string& key) { return key.substr(key.rfind('.') + 1); };
  auto rank = [&](const SearchVariable& v) {
    if (row_prefix(v.key).empty()) return 2;
    return field(v.key) == "count" ? 0 : field(v.key) == "profile" ? 1 : 2;
  };
  std::stable_sort(vars.begin(), vars.end(), [&](auto& a, auto& b) { return rank(a) < rank(b); });
  auto find_var = [&](const std::string& key) -> const SearchVariable* {
    for (const auto& v : vars)
      if (v.key == key) return &v;
    return nullptr;
  };
  std::vector<std::string> problems;
  std::vector<opt::Variable> out;
  for (const auto& v : vars) {
    opt::Variable ov;
    ov.name = v.key;
    ov.domain = domain_of(v);
    const std::string row = row_prefix(v.key);
    const SearchVariable* count = row.empty() ? nullptr : find_var(row + "count");
    const SearchVariable* profile = row.empty() ? nullptr : find_var(row + "profile");
    const std::vector<std::string> users = profiles_using_key(v.key);
    if (!users.empty()) {
      if (profile) {
        std::vector<std::string> when;
        for (const auto& ch : profile->choices)
          if (std::find(users.begin(), users.end(), choice_label(ch)) != users.end()) when.push_back(choice_label(ch));
        if (when.empty()) problems.push_back(c.path + ": search.\"" + v.key + "\": used by none of the searched profiles");
        ov.active_when = opt::WhenChoice{profile->key, when};
      } else {
        // the row's profile as the file gives it (a row named in the key, or the single table)
        const std::string name = row.size() > 8 ? row.substr(8, row.size() - 9) : "";
        const LiftersSpec* spec_row = c.find_lifter_row(name);
        const std::string fixed = spec_row ? spec_row->profile : c.lifter_rows.front().profile;
        if (std::find(users.begin(), users.end(), fixed) == users.end())
          problems.push_back(c.path + ": search.\"" + v.key + "\": not used by profile '" + fixed + "'");
        // no bars, no profile: a design of count 0 is the same plain shell whatever this key says (with a
        // searched profile the condition nests through the profile's own count condition)
        if (count && count->min <= 0) ov.active_when = opt::WhenNonZero{count->key};
      }
    } else if (count && count->min <= 0 && v.key != count->key) {
      ov.active_when = opt::WhenNonZero{count->key};
    }
    out.push_back(ov);
  }
  if (!problems.empty()) throw core::InputError(problems);
  return {opt::DesignSpace(out, constraint), vars};
}

std::vector<KeyValue> design_values(const MillSpace& s, const opt::Design& d) {
  const std::vector<bool> active = s.space.active(d);
  std::vector<KeyValue> values;
  for (std::size_t i = 0; i < s.variables.size(); ++i) {
    if (!active[i]) continue;
    const SearchVariable& v = s.variables[i];
    const double x = d.values[i];
    if (v.kind == SearchVariable::Kind::categorical) {
      values.push_back({v.key, v.choice_values.at(static_cast<std::size_t>(x))});
    } else if (v.kind == SearchVariable::Kind::integer) {
      values.push_back({v.key, Node::integer(std::lround(x))});
    } else {
      // a whole number for an integer setting is that integer (a fractional one is refused by the reader)
      const KeyInfo* info = find_key(v.key);
      const bool whole = info && info->type == KeyType::integer && x == std::round(x) && std::abs(x) < 9e15;
      values.push_back({v.key, whole ? Node::integer(static_cast<std::int64_t>(x)) : Node::number(x)});
    }
  }
  return values;
}

std::string design_problems(const SpecSource& base, const MillSpace& space, const opt::Design& d) {
  std::string reason;
  try {
    const MillSpec c = read_spec_with(base, design_values(space, d), "design");
    for (const auto& p : layout_problems(c)) reason += (reason.empty() ? "" : "; ") + p;
  } catch (const core::InputError& e) {
    for (const auto& p : e.problems()) reason += (reason.empty() ? "" : "; ") + p;
  }
  return reason;
}

opt::Evaluation evaluate_design(const SpecSource& base, const MillSpace& space, const opt::Design& d,
                                const std::vector<ObjectiveSpec>& objectives, std::uint64_t seed, int threads) {
  MillSpec c = read_spec_with(base, design_values(space, d), "design");
  c.run.seed = seed;
  if (c.run.settings.threads == 0) c.run.settings.threads = threads;
  const Evaluation e = evaluate_config(c, false);
  // A run whose energy books do not close went numerically wrong: its figures would mislead the surrogate.
  if (const EnergyCheck energy = check_energy_balance(c, e.run); !energy.ok && !energy.allowed)
    throw core::RunError(energy.message() + "; set run.allow_energy_mismatch = true to keep such runs");
  opt::Evaluation out;
  for (const auto& ob : objectives) {
    const objectives::ObjectiveInfo* info = objectives::find_objective(ob.name);
    if (!info) throw core::RunError("objective " + ob.name + " is not one this liftopt computes");
    const dem::Estimate x = info->value(e.objectives);
    if (!std::isfinite(x.mean)) throw core::RunError("objective " + ob.name + " is undefined for this design (no data in the window)");
    out.means.push_back(ob.maximize ? -x.mean : x.mean);
    // unknown (NaN: a window of one batch has no scatter to measure) stays unknown: archived as null, printed
    // without a ±, and no known noise for the GP; 0 would claim an exact figure
    out.stderrs.push_back(x.stderr_);
  }
  out.extra_json = evaluation_json(c, e).dump();
  return out;
}

}  // namespace liftopt::study
