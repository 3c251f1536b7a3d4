#include "optimizer/result_document.hpp"

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "core/error.hpp"

namespace liftopt::optimizer {

std::string bare_objective_name(const std::string& archive_name) {
  const auto colon = archive_name.rfind(':');
  return colon == std::string::npos ? archive_name : archive_name.substr(0, colon);
}

bool objective_is_maximised(const std::string& archive_name) {
  const auto colon = archive_name.rfind(':');
  return colon != std::string::npos && archive_name.substr(colon + 1) == "max";
}

namespace {

const char* json_type(const nlohmann::json& j) {
  if (j.is_null()) return "null";
  if (j.is_boolean()) return "a boolean";
  if (j.is_number()) return "a number";
  if (j.is_string()) return "a string";
  if (j.is_array()) return "an array";
  return "an object";
}

}  // namespace

ResultDocument read_result_document(const std::string& text, const std::string& where,
                                    const std::vector<std::string>& objectives) {
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded())
    throw core::InputError(where + ": not valid JSON (expected {\"objectives\": {...}} or {\"error\": \"...\"})");
  if (!j.is_object())
    throw core::InputError(where + ": the result is " + json_type(j) + " (expected a JSON object with \"objectives\" or \"error\")");
  ResultDocument out;
  if (const auto e = j.find("error"); e != j.end()) {
    if (!e->is_string()) throw core::InputError(where + ": \"error\" is " + json_type(*e) + " (expected the reason as a string)");
    out.error = e->get<std::string>();
    if (out.error.empty()) out.error = "(the simulation gave an empty error)";
    return out;
  }
  const auto obj = j.find("objectives");
  if (obj == j.end() || !obj->is_object())
    throw core::InputError(where + ": no \"objectives\" object and no \"error\" (expected {\"objectives\": {\"NAME\": {\"mean\": X, \"stderr\": S}}})");
  std::vector<std::string> problems;
  for (const auto& name : objectives) {
    const std::string bare = bare_objective_name(name);
    const auto it = obj->find(bare);
    double mean = std::numeric_limits<double>::quiet_NaN(), se = std::numeric_limits<double>::quiet_NaN();
    if (it == obj->end()) {
      problems.push_back(where + ": objectives." + bare + ": missing (the search needs every one of its objectives)");
      continue;
    }
    if (it->is_number()) {
      mean = it->get<double>();
    } else if (it->is_object()) {
      const auto m = it->find("mean");
      if (m == it->end() || !m->is_number()) {
        problems.push_back(where + ": objectives." + bare + ".mean: " + (m == it->end() ? std::string("missing") : std::string("is ") + json_type(*m)) +
                           " (expected a number)");
        continue;
      }
      mean = m->get<double>();
      if (const auto s = it->find("stderr"); s != it->end() && !s->is_null()) {
        if (!s->is_number() || !std::isfinite(s->get<double>()) || s->get<double>() < 0) {
          problems.push_back(where + ": objectives." + bare + ".stderr: " + (s->is_number() ? s->dump() : std::string(json_type(*s))) +
                             " (expected a finite number >= 0, or null when unknown)");
          continue;
        }
        se = s->get<double>();
      }
    } else {
      problems.push_back(where + ": objectives." + bare + ": is " + json_type(*it) + " (expected a number or {\"mean\": X, \"stderr\": S})");
      continue;
    }
    if (!std::isfinite(mean)) {
      problems.push_back(where + ": objectives." + bare + ".mean: not a finite number");
      continue;
    }
    out.evaluation.means.push_back(objective_is_maximised(name) ? -mean : mean);
    out.evaluation.stderrs.push_back(se);
  }
  if (!problems.empty()) throw core::InputError(problems);
  if (const auto x = j.find("extra"); x != j.end()) out.evaluation.extra_json = x->dump();
  out.ok = true;
  return out;
}

}  // namespace liftopt::optimizer
