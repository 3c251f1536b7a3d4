#include "app/config.hpp"

#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <toml++/toml.h>

#include "core/error.hpp"
#include "core/text.hpp"
#include "study/read_spec.hpp"

namespace liftopt::app {
namespace {

study::SourcePosition position(const toml::source_region& s) {
  return {static_cast<int>(s.begin.line), static_cast<int>(s.begin.column)};
}

/// A TOML value as the study's typed tree, with the file positions of the value and of its key.
study::Node to_node(const toml::node& n, study::SourcePosition key_where = {}) {
  const study::SourcePosition where = position(n.source());
  if (const toml::table* t = n.as_table()) {
    study::Node table(study::Table{}, where, key_where);
    for (auto&& [k, v] : *t) (*table.as_table())[std::string(k.str())] = to_node(v, position(k.source()));
    return table;
  }
  if (const toml::array* a = n.as_array()) {
    study::Node array(study::Array{}, where, key_where);
    for (const toml::node& e : *a) array.as_array()->push_back(to_node(e));
    return array;
  }
  if (const auto* s = n.as_string()) return study::Node(s->get(), where, key_where);
  if (const auto* i = n.as_integer()) return study::Node(static_cast<std::int64_t>(i->get()), where, key_where);
  if (const auto* f = n.as_floating_point()) return study::Node(f->get(), where, key_where);
  if (const auto* b = n.as_boolean()) return study::Node(b->get(), where, key_where);
  // dates and times: no setting takes one; the reader names the type it wanted
  std::ostringstream os;
  n.visit([&](auto&& v) { os << v; });
  return study::Node(os.str(), where, key_where);
}

/// What a TOML error on a [lifters] or [[lifters]] header means for a mill config: TOML refuses a table and an
/// array of tables of one name, so the message says which two forms were mixed; "" for other errors.
std::string lifter_forms_hint(const std::string& path, int line) {
  std::ifstream in(path);
  std::string text;
  for (int i = 0; i < line && std::getline(in, text); ++i) {
  }
  const auto first = text.find_first_not_of(" \t");
  if (first == std::string::npos) return "";
  text = text.substr(first);
  if (text.rfind("[lifters]", 0) != 0 && text.rfind("[[lifters]]", 0) != 0) return "";
  return " (a config gives one [lifters] table or [[lifters]] rows, not both: make every lifter table a named "
         "[[lifters]] row)";
}

}  // namespace

study::Node parse_setting_value(const std::string& spec, const std::string& text) {
  try {
    const toml::table t = toml::parse("v = " + text);
    study::Node n = to_node(*t.get("v"));
    return study::Node(n.value());  // no file position: the message names the --set instead
  } catch (const toml::parse_error& e) {
    // Something that starts like a number and is not one (-1e400, 1e, 0x) is a mistyped number, not a word.
    const auto first = text.find_first_not_of(" \t");
    const char c = first == std::string::npos ? ' ' : text[first];
    if (std::isdigit(static_cast<unsigned char>(c)) || ((c == '-' || c == '+' || c == '.') && first + 1 < text.size() &&
                                                        std::isdigit(static_cast<unsigned char>(text[first + 1]))))
      throw core::InputError("--set " + spec + ": " + text + " is not a TOML number (" + std::string(e.description()) +
                             "; allowed: a finite number within +-1.8e308, an integer within +-2^63, inf, nan)");
    return study::Node::text(text);  // a bare word, e.g. --set lifters.profile=trapezoidal
  }
}

namespace {

/// Applies one `--set KEY=VALUE` to the settings.
void apply_override(study::SpecSource& source, const std::string& spec) {
  // A newline would end the TOML value early and silently drop what follows it; a tab or other control
  // character is never part of a key or a value the reader accepts.
  for (std::size_t i = 0; i < spec.size(); ++i) {
    const auto b = static_cast<unsigned char>(spec[i]);
    if (b < 0x20 || b == 0x7F)
      throw core::InputError("--set " + core::printable(spec) + ": control character " + core::printable(spec.substr(i, 1)) +
                             " at position " + std::to_string(i + 1) +
                             " (allowed: one line of printable text, e.g. --set lifters.count=8)");
  }
  if (const std::size_t bad = core::invalid_utf8_at(spec); bad != std::string::npos)
    throw core::InputError("--set " + core::printable(spec) + ": byte " + core::printable(spec.substr(bad, 1)) + " at position " +
                           std::to_string(bad + 1) + " is not UTF-8 (allowed: UTF-8 text)");
  const auto eq = spec.find('=');
  if (eq == std::string::npos || eq == 0)
    throw core::InputError("--set " + spec + ": expected section.key=value (e.g. --set lifters.count=8)");
  const std::string key = spec.substr(0, eq), value_text = spec.substr(eq + 1);
  study::set_value(source, key, parse_setting_value(spec, value_text), "--set " + spec);
}

}  // namespace

study::SpecSource load_config_source(const std::string& path, const std::vector<std::string>& overrides) {
  // The path goes into every message, the JSON and the archive, which hold UTF-8 only: refuse it here rather
  // than after the DEM has run.
  if (const std::size_t bad = core::invalid_utf8_at(path); bad != std::string::npos)
    throw core::InputError(core::printable(path) + ": the config file name has byte " + core::printable(path.substr(bad, 1)) +
                           " at position " + std::to_string(bad + 1) +
                           ", which is not UTF-8 (allowed: a UTF-8 file name; rename or link the file)");
  if (!std::filesystem::exists(path)) throw core::InputError(path + ": no such file");
  if (std::filesystem::is_directory(path)) throw core::InputError(path + ": is a directory, not a config file");
  study::SpecSource source;
  source.file = path;
  try {
    source.document = to_node(toml::parse_file(path));
  } catch (const toml::parse_error& e) {
    throw core::InputError(path + ":" + std::to_string(e.source().begin.line) + ":" +
                           std::to_string(e.source().begin.column) + ": malformed TOML: " + std::string(e.description()) +
                           lifter_forms_hint(path, static_cast<int>(e.source().begin.line)));
  }
  return apply_overrides(std::move(source), overrides);
}

study::SpecSource apply_overrides(study::SpecSource source, const std::vector<std::string>& overrides) {
  for (const auto& o : overrides) apply_override(source, o);
  return source;
}

study::MillSpec load_config(const std::string& path, const std::vector<std::string>& overrides) {
  return study::read_spec(load_config_source(path, overrides));
}

}  // namespace liftopt::app
