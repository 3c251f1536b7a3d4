#include "study/generic_search.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>

#include "core/error.hpp"
#include "core/text.hpp"
#include "optimizer/archive.hpp"
#include "study/external_evaluator.hpp"

namespace liftopt::study {
namespace {

namespace opt = liftopt::optimizer;

std::string where(const SpecSource& source, const Node* n, const std::string& key, bool of_key = false) {
  if (auto it = source.set_by.find(key); it != source.set_by.end()) return it->second;
  const SourcePosition p = n ? (of_key ? n->key_where() : n->where()) : SourcePosition{};
  if (p.line > 0) return source.file + ":" + std::to_string(p.line) + ":" + std::to_string(p.column);
  return source.file;
}

/// A name of the user's own: letters, digits, _ . - (not starting with a digit); the request and the archive
/// carry it as it is.
bool free_name(const std::string& s) {
  if (s.empty() || std::isdigit(static_cast<unsigned char>(s[0]))) return false;
  return std::all_of(s.begin(), s.end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '-'; });
}

nlohmann::json json_of(const Node& n) {
  if (const auto* s = n.as_string()) return *s;
  if (n.is_integer()) return *n.as_integer();
  if (n.is_floating_point()) return *n.as_double();
  if (n.is_boolean()) return *n.as_boolean();
  return n.literal();
}

}  // namespace

bool is_generic_problem(const SpecSource& source) { return !source.document.contains("mill"); }

GenericSearch::GenericSearch(std::shared_ptr<const SpecSource> source) : source_(std::move(source)) {
  const SpecSource& src = *source_;
  const Node& doc = src.document;
  std::vector<std::string> problems;
  auto problem = [&](const Node* n, const std::string& key, const std::string& what, bool of_key = false) {
    problems.push_back(where(src, n, key, of_key) + ": " + key + ": " + what);
  };
  for (auto&& [k, v] : *doc.as_table())
    if (k != "search")
      problem(&v, k, "unknown table (a problem that is not a mill has [search] and [search.evaluator] only; a mill config "
                     "needs [mill])", true);
  const Node* t = doc.get("search");
  if (!t || !t->is_table()) {
    problems.push_back(src.file + ": [search]: missing required table (with objectives, the variables and [search.evaluator])");
    throw core::InputError(problems);
  }
  const std::string p = "search.";
  auto integer = [&](const char* key, int lo, int hi, int& out) {
    const Node* n = t->get(key);
    if (!n) return;
    if (!n->is_integer() || *n->as_integer() < lo || *n->as_integer() > hi)
      problem(n, p + key, "must be an integer from " + std::to_string(lo) + " to " + std::to_string(hi) + " (got " + n->shown() + ")");
    else out = static_cast<int>(*n->as_integer());
  };
  integer("initial_designs", 1, 10000, initial_designs_);
  integer("batch", 1, 256, batch_);
  integer("budget", 1, 100000, budget_);
  std::map<std::string, std::string> units;
  std::vector<double> reference;
  std::vector<opt::Variable> vars;
  for (auto&& [k, v] : *t->as_table()) {
    const std::string key = k;
    if (key == "initial_designs" || key == "batch" || key == "budget") continue;
    if (key == "evaluator") {
      if (auto e = read_evaluator_table(src, v, problems)) evaluator_ = *e;
      continue;
    }
    if (key == "objectives") {
      const Array* arr = v.as_array();
      if (!arr || arr->empty()) {
        problem(&v, p + key, "must be a non-empty array of \"name:min\" or \"name:max\" strings (got " + v.shown() + ")");
        continue;
      }
      for (const Node& e : *arr) {
        const std::string* s = e.as_string();
        const auto colon = s ? s->rfind(':') : std::string::npos;
        const std::string name = s && colon != std::string::npos ? s->substr(0, colon) : "";
        const std::string dir = s && colon != std::string::npos ? s->substr(colon + 1) : "";
        if (!free_name(name) || (dir != "min" && dir != "max")) {
          problem(&e, p + key, "bad objective (got " + e.shown() + "; allowed NAME:min or NAME:max, NAME of letters, digits, _ . -)");
          continue;
        }
        if (std::any_of(objectives_.begin(), objectives_.end(), [&](auto& o) { return o.name == name; })) {
          problem(&e, p + key, "objective " + name + " given twice (got " + e.shown() + ")");
          continue;
        }
        objectives_.push_back({name, dir == "max", ""});
      }
      continue;
    }
    if (key == "units") {
      if (!v.is_table()) {
        problem(&v, p + key, "must be a table of objective name = \"unit\" (got " + v.type_name() + " " + v.shown() + ")");
        continue;
      }
      for (auto&& [name, u] : *v.as_table()) {
        if (!u.is_string()) problem(&u, p + key + "." + name, "must be a string (got " + u.type_name() + " " + u.shown() + ")");
        else units[name] = *u.as_string();
      }
      continue;
    }
    if (key == "reference_point") {
      const Array* arr = v.as_array();
      bool good = arr && !arr->empty();
      if (arr)
        for (const Node& e : *arr) good = good && e.is_number() && e.as_double() && std::isfinite(*e.as_double());
      if (!good) {
        problem(&v, p + key, "must be a non-empty array of finite numbers, one per objective in its own unit (got " + v.shown() + ")");
        continue;
      }
      for (const Node& e : *arr) reference.push_back(*e.as_double());
      continue;
    }
    if (key == "target_relative_stderr") {
      problem(&v, p + key, "is for liftopt's own DEM runs (an outside simulation decides its own run length)", true);
      continue;
    }
    // a design variable of a free name
    const std::string vkey = p + key;
    if (!free_name(key)) {
      problem(&v, vkey, "a variable's name is letters, digits, _ . - not starting with a digit (known keys: objectives, units, "
                        "reference_point, initial_designs, batch, budget, evaluator)", true);
      continue;
    }
    Variable var{key, SearchVariable::Kind::continuous, {}};
    opt::Variable ov;
    ov.name = key;
    if (v.is_table()) {
      for (auto&& [rk, rv] : *v.as_table())
        if (rk != "min" && rk != "max") problem(&rv, vkey + "." + rk, "unknown key (known: min, max)", true);
      const Node* lo = v.get("min");
      const Node* hi = v.get("max");
      double lo_x = NAN, hi_x = NAN;
      if (lo && lo->is_number() && lo->as_double()) lo_x = *lo->as_double();
      if (hi && hi->is_number() && hi->as_double()) hi_x = *hi->as_double();
      if (!std::isfinite(lo_x) || !std::isfinite(hi_x)) {
        problem(&v, vkey, "a range needs finite numeric min and max, e.g. { min = 0.0, max = 1.0 } (got " + v.shown() + ")");
        continue;
      }
      if (!(lo_x < hi_x)) {
        problem(&v, vkey, "min must be below max (got min = " + lo->literal() + ", max = " + hi->literal() + ")");
        continue;
      }
      if (lo->is_integer() && hi->is_integer()) {
        var.kind = SearchVariable::Kind::integer;
        ov.domain = opt::Integer{static_cast<long>(*lo->as_integer()), static_cast<long>(*hi->as_integer())};
      } else {
        ov.domain = opt::Continuous{lo_x, hi_x};
      }
    } else if (const Array* choices = v.as_array()) {
      var.kind = SearchVariable::Kind::categorical;
      std::vector<std::string> labels;
      bool good = choices->size() >= 2;
      for (const Node& e : *choices) {
        good = good && (e.is_string() || e.is_number() || e.is_boolean());
        labels.push_back(e.is_string() ? *e.as_string() : e.literal());
        var.choices.push_back(json_of(e));
      }
      std::vector<std::string> sorted = labels;
      std::sort(sorted.begin(), sorted.end());
      if (!good || std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()) {
        problem(&v, vkey, "a list of choices needs at least two different strings or numbers (got " + v.shown() + ")");
        continue;
      }
      ov.domain = opt::Categorical{labels};
    } else {
      problem(&v, vkey, "must be a range { min = ..., max = ... } or a list of choices (got " + v.type_name() + " " + v.shown() + ")");
      continue;
    }
    variables_.push_back(std::move(var));
    vars.push_back(std::move(ov));
  }
  if (!t->contains("evaluator"))
    problems.push_back(src.file + ": [search.evaluator]: missing (a problem that is not a mill is evaluated by a command of "
                       "yours: [search.evaluator] command = \"...\")");
  if (!t->contains("objectives"))
    problems.push_back(src.file + ": search.objectives: missing required key (e.g. objectives = [\"f1:min\", \"f2:min\"])");
  if (vars.empty() && problems.empty())
    problems.push_back(src.file + ": [search]: no design variables (add e.g. x1 = { min = 0.0, max = 1.0 })");
  for (const auto& [name, unit] : units) {
    if (std::none_of(objectives_.begin(), objectives_.end(), [&](auto& o) { return o.name == name; }))
      problem(t->get("units")->get(name), p + "units." + name, "not a searched objective (got \"" + unit + "\")");
  }
  for (auto& o : objectives_)
    if (auto u = units.find(o.name); u != units.end()) o.unit = u->second;
  if (!reference.empty() && reference.size() != objectives_.size() && !objectives_.empty())
    problem(t->get("reference_point"), p + "reference_point",
            std::to_string(reference.size()) + " values for " + std::to_string(objectives_.size()) + " objectives (allowed: one per objective, in order)");
  if (!problems.empty()) throw core::InputError(problems);
  for (std::size_t k = 0; k < reference.size(); ++k) reference_point_.push_back(objectives_[k].maximize ? -reference[k] : reference[k]);
  spec_.space = opt::DesignSpace(std::move(vars));
  for (const auto& o : objectives_) spec_.objectives.push_back(o.archive_name());
  identity_ = external_evaluator_identity(evaluator_);
  identity_["problem.kind"] = "\"generic\"";
}

std::vector<std::string> GenericSearch::variable_keys() const {
  std::vector<std::string> keys;
  for (const auto& v : variables_) keys.push_back(v.name);
  return keys;
}

nlohmann::json GenericSearch::request(const opt::Design& d, std::uint64_t seed) const {
  nlohmann::json design = nlohmann::json::object();
  for (std::size_t i = 0; i < variables_.size(); ++i) {
    const Variable& v = variables_[i];
    const double x = d.values.at(i);
    if (v.kind == SearchVariable::Kind::categorical) design[v.name] = v.choices.at(static_cast<std::size_t>(x));
    else if (v.kind == SearchVariable::Kind::integer) design[v.name] = std::llround(x);
    else design[v.name] = x;
  }
  nlohmann::json j;
  j["liftopt"] = opt::liftopt_build();
  j["seed"] = seed;
  j["objectives"] = spec_.objectives;
  j["design"] = std::move(design);
  j["config"] = source_->file.empty() ? nlohmann::json(nullptr)
                                      : nlohmann::json(std::filesystem::absolute(source_->file).lexically_normal().string());
  return j;
}

opt::Evaluator GenericSearch::evaluator(const std::string& archive_path) const {
  // the request needs only the variables and objective names: copies, so the evaluator outlives this object
  auto self = std::make_shared<GenericSearch>(*this);
  return external_evaluator(evaluator_, archive_path, spec_.objectives,
                            [self](const opt::Design& d, std::uint64_t seed) { return self->request(d, seed); });
}

}  // namespace liftopt::study
