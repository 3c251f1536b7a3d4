#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "app/commands.hpp"
#include "app/evaluation.hpp"
#include "app/output.hpp"
#include "core/error.hpp"

namespace liftopt::app {

std::vector<std::string> read_design_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw core::InputError(path + ": cannot read the design file");
  std::vector<std::string> overrides;
  std::vector<std::string> problems;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const auto hash = line.find('#');
    if (hash != std::string::npos && line.find('"') == std::string::npos) line.erase(hash);
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos) continue;
    const auto eq = line.find('=');
    if (eq == std::string::npos) {
      problems.push_back(path + ":" + std::to_string(number) + ": expected `section.key = value` (got \"" + line + "\")");
      continue;
    }
    auto trim = [](std::string s) {
      const auto a = s.find_first_not_of(" \t\r\""), b = s.find_last_not_of(" \t\r\"");
      return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
    };
    std::string key = trim(line.substr(0, eq));
    std::string value = line.substr(eq + 1);
    const auto v0 = value.find_first_not_of(" \t"), v1 = value.find_last_not_of(" \t\r");
    value = v0 == std::string::npos ? "" : value.substr(v0, v1 - v0 + 1);
    overrides.push_back(key + "=" + value);
  }
  if (!problems.empty()) throw core::InputError(problems);
  return overrides;
}

int run_evaluate(const EvaluateOptions& o) {
  std::vector<std::string> overrides;
  if (!o.design_file.empty()) overrides = read_design_file(o.design_file);
  overrides.insert(overrides.end(), o.overrides.begin(), o.overrides.end());
  const Config config = load_config(o.config, overrides);
  for (const auto& w : config.warnings) std::cerr << "liftopt: " << w << '\n';
  const Evaluation e = evaluate_config(config, !o.quiet);
  std::cout << evaluation_report(config, e);
  if (!o.json_path.empty()) write_file_atomically(o.json_path, evaluation_json(config, e).dump(2) + "\n");
  if (!o.csv_path.empty()) write_file_atomically(o.csv_path, time_series_csv(e));
  return 0;
}

}  // namespace liftopt::app
