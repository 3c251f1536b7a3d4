#include "study/external_evaluator.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/error.hpp"
#include "core/text.hpp"

namespace liftopt::study {
namespace {

namespace fs = std::filesystem;

/// Where a value came from: what set it on top of the file (--set, --evaluator-command), else file:line:col.
std::string where(const SpecSource& source, const Node* n, const std::string& key, bool of_key = false) {
  if (auto it = source.set_by.find(key); it != source.set_by.end()) return it->second;
  const SourcePosition p = n ? (of_key ? n->key_where() : n->where()) : SourcePosition{};
  if (p.line > 0) return source.file + ":" + std::to_string(p.line) + ":" + std::to_string(p.column);
  return source.file;
}

std::string config_dir_of(const SpecSource& source) {
  const fs::path file = source.file.empty() ? fs::current_path() / "config" : fs::absolute(source.file);
  return file.parent_path().lexically_normal().string();
}

/// A path from the config's folder (an absolute one as it is).
std::string from_config(const std::string& config_dir, const std::string& path) {
  const fs::path p(path);
  return (p.is_absolute() ? p : fs::path(config_dir) / p).lexically_normal().string();
}

/// The words of a command (split at blanks, quotes around a word dropped), {config_dir} replaced.
std::vector<std::string> command_words(const std::string& command, const std::string& config_dir) {
  std::string text = command;
  for (std::size_t at; (at = text.find("{config_dir}")) != std::string::npos;) text.replace(at, 12, config_dir);
  std::vector<std::string> words;
  std::istringstream in(text);
  for (std::string w; in >> w;) {
    if (w.size() >= 2 && (w.front() == '\'' || w.front() == '"') && w.back() == w.front()) w = w.substr(1, w.size() - 2);
    words.push_back(w);
  }
  return words;
}

/// The first of {request}, {result}, {work_dir}, {config_dir} that stands inside single or double quotes of the
/// command ("" when none): each is replaced by a shell-quoted path, which quotes around it would break.
std::string quoted_placeholder(const std::string& command) {
  char quote = 0;
  for (std::size_t i = 0; i < command.size(); ++i) {
    const char ch = command[i];
    if (quote == 0 && ch == '\\') {
      ++i;  // an escaped character outside quotes
    } else if (quote == 0 && (ch == '\'' || ch == '"')) {
      quote = ch;
    } else if (quote != 0 && ch == quote) {
      quote = 0;
    } else if (quote != 0 && ch == '{') {
      for (const char* name : {"{request}", "{result}", "{work_dir}", "{config_dir}"})
        if (command.compare(i, std::strlen(name), name) == 0) return name;
    }
  }
  return "";
}

bool system_file(const std::string& path) {
  for (const char* dir : {"/usr/", "/bin/", "/sbin/", "/lib/", "/lib64/", "/etc/"})
    if (path.rfind(dir, 0) == 0) return true;
  return false;
}

}  // namespace

const std::vector<std::string>& evaluator_keys() {
  static const std::vector<std::string> keys = {"command", "timeout_s", "work_dir", "version", "inputs", "stderr_lines"};
  return keys;
}

std::optional<ExternalEvaluatorSpec> read_evaluator_table(const SpecSource& source, const Node& table,
                                                          std::vector<std::string>& problems) {
  const std::string p = "search.evaluator.";
  const std::size_t before = problems.size();
  auto problem = [&](const Node* n, const std::string& key, const std::string& what) {
    problems.push_back(where(source, n, p + key) + ": " + p + key + ": " + what);
  };
  if (!table.is_table()) {
    problems.push_back(where(source, &table, "search.evaluator") + ": search.evaluator: must be a table [search.evaluator] "
                       "with command = \"...\" (got " + table.type_name() + " " + table.shown() + ")");
    return std::nullopt;
  }
  ExternalEvaluatorSpec e;
  e.config_dir = config_dir_of(source);
  for (auto&& [k, v] : *table.as_table()) {
    const std::string key = k;
    const std::vector<std::string>& known = evaluator_keys();
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      std::string list;
      for (const auto& x : known) list += (list.empty() ? "" : ", ") + x;
      problems.push_back(where(source, &v, p + key, true) + ": " + p + key + ": unknown key (known: " + list + ")");
    }
  }
  auto text = [&](const std::string& key, bool required) -> std::optional<std::string> {
    const Node* n = table.get(key);
    if (!n) {
      if (required) problems.push_back(where(source, &table, "search.evaluator") + ": " + p + key +
                                       ": missing required key (the command that evaluates a design, e.g. "
                                       "command = \"/usr/bin/python3 {config_dir}/my_model.py\")");
      return std::nullopt;
    }
    if (!n->is_string()) {
      problem(n, key, "must be a string (got " + n->type_name() + " " + n->shown() + ")");
      return std::nullopt;
    }
    return *n->as_string();
  };
  if (auto c = text("command", true)) {
    if (c->find_first_not_of(" \t") == std::string::npos) problem(table.get("command"), "command", "must not be empty (got \"" + *c + "\")");
    else if (c->find_first_of("\n\r") != std::string::npos)
      problem(table.get("command"), "command", "must be one line (got a line break; join the lines with ; or && , or put them in a script)");
    else if (const std::string q = quoted_placeholder(*c); !q.empty())
      problem(table.get("command"), "command",
              q + " is inside quotes (got \"" + *c + "\"): liftopt replaces it by a path already quoted for the shell, so write it bare");
    else e.command = *c;
  }
  if (const Node* n = table.get("timeout_s")) {
    const std::optional<double> x = n->is_number() ? n->as_double() : std::nullopt;
    if (!x || !std::isfinite(*x) || !(*x > 0))
      problem(n, "timeout_s", "must be a number of seconds > 0 (got " + n->shown() + "; leave it out for no time-out)");
    else e.timeout_s = *x;
  }
  if (auto w = text("work_dir", false)) {
    if (w->empty()) problem(table.get("work_dir"), "work_dir", "must not be empty (leave it out for ARCHIVE-STEM.runs next to the archive)");
    else e.work_dir = from_config(e.config_dir, *w);
  }
  if (auto v = text("version", false)) e.version = *v;
  if (const Node* n = table.get("stderr_lines")) {
    const std::optional<std::int64_t> x = n->is_integer() ? n->as_integer() : std::nullopt;
    if (!x || *x < 0 || *x > 10000) problem(n, "stderr_lines", "must be an integer from 0 to 10000 (got " + n->shown() + ")");
    else e.stderr_lines = static_cast<int>(*x);
  }
  if (const Node* n = table.get("inputs")) {
    const Array* arr = n->as_array();
    if (!arr) problem(n, "inputs", "must be an array of file names (got " + n->type_name() + " " + n->shown() + ")");
    else
      for (const Node& f : *arr) {
        if (!f.is_string() || f.as_string()->empty()) {
          problem(&f, "inputs", "each entry must be a file name (got " + f.shown() + ")");
          continue;
        }
        const std::string path = from_config(e.config_dir, *f.as_string());
        if (!fs::is_regular_file(path)) problem(&f, "inputs", "no such file " + path + " (got " + f.shown() + "; relative to the config's folder)");
        else e.inputs.push_back(path);
      }
  }
  // the command runs in each design's work folder: a file next to the config named without a folder would not be
  // found there, and every evaluation would fail
  if (!e.command.empty() && e.command.find("{config_dir}") == std::string::npos)
    for (const auto& w : command_words(e.command, e.config_dir)) {
      if (fs::path(w).is_absolute() || w.find('{') != std::string::npos) continue;
      const fs::path beside = fs::path(e.config_dir) / w;
      std::error_code ec;
      if (fs::is_regular_file(beside, ec))
        problem(table.get("command"), "command",
                "'" + w + "' is a file next to the config, but the command runs in each design's work folder (got \"" + e.command +
                    "\"; allowed: an absolute path, or {config_dir}/" + w + ")");
    }
  if (problems.size() != before) return std::nullopt;
  return e;
}

std::map<std::string, std::string> external_evaluator_identity(const ExternalEvaluatorSpec& e) {
  std::map<std::string, std::string> id;
  id["evaluator.kind"] = "\"external\"";
  id["evaluator.command"] = nlohmann::json(e.command).dump();
  id["evaluator.version"] = nlohmann::json(e.version).dump();
  std::vector<std::string> files = e.inputs;
  for (const auto& w : command_words(e.command, e.config_dir)) {
    if (w.find('{') != std::string::npos || system_file(w)) continue;
    std::error_code ec;
    if (fs::path(w).is_absolute() && fs::is_regular_file(w, ec)) files.push_back(fs::path(w).lexically_normal().string());
  }
  for (const auto& f : files) id["evaluator.file." + f] = "\"fnv1a64:" + optimizer::file_fingerprint(f) + "\"";
  return id;
}

std::string evaluator_work_root(const ExternalEvaluatorSpec& e, const std::string& archive_path) {
  if (!e.work_dir.empty()) return e.work_dir;
  // an archive kept in memory has no folder of its own: the runs go to liftopt.runs in the current folder
  if (archive_path.empty() || archive_path == ":memory:") return (fs::current_path() / "liftopt.runs").string();
  const fs::path a = fs::absolute(archive_path);
  return (a.parent_path() / (a.stem().string() + ".runs")).lexically_normal().string();
}

optimizer::Evaluator external_evaluator(const ExternalEvaluatorSpec& e, const std::string& archive_path,
                                        const std::vector<std::string>& objectives, optimizer::RequestBuilder request) {
  optimizer::CommandEvaluatorSettings s;
  s.command = e.command;
  s.timeout_s = e.timeout_s;
  s.work_root = evaluator_work_root(e, archive_path);
  s.config_dir = e.config_dir;
  s.objectives = objectives;
  s.stderr_tail_lines = e.stderr_lines;
  return optimizer::make_command_evaluator(std::move(s), std::move(request));
}

}  // namespace liftopt::study
