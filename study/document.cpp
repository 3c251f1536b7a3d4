#include "study/document.hpp"

#include <algorithm>
#include <sstream>

#include "core/error.hpp"
#include "core/text.hpp"

namespace liftopt::study {

std::optional<bool> Node::as_boolean() const {
  if (const bool* b = std::get_if<bool>(&value_)) return *b;
  return std::nullopt;
}

std::optional<std::int64_t> Node::as_integer() const {
  if (const std::int64_t* i = std::get_if<std::int64_t>(&value_)) return *i;
  return std::nullopt;
}

std::optional<double> Node::as_double() const {
  if (const double* f = std::get_if<double>(&value_)) return *f;
  if (const std::int64_t* i = std::get_if<std::int64_t>(&value_)) {
    if (*i > max_exact_integer || *i < -max_exact_integer) return std::nullopt;
    return static_cast<double>(*i);
  }
  return std::nullopt;
}

const Node* Node::get(std::string_view key) const {
  const Table* t = as_table();
  if (!t) return nullptr;
  const auto it = t->find(std::string(key));
  return it == t->end() ? nullptr : &it->second;
}

Node* Node::get(std::string_view key) {
  Table* t = as_table();
  if (!t) return nullptr;
  const auto it = t->find(std::string(key));
  return it == t->end() ? nullptr : &it->second;
}

namespace {

std::string double_literal(double x) {
  std::string s = core::number_literal(x);
  // TOML tells a float from an integer by its point or exponent; inf and nan are floats already
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

/// A row name for an example in a message: the first row's.
std::string row_example(const Array& rows) {
  for (const Node& row : rows)
    if (const Node* name = row.get("name"); name && name->as_string()) return *name->as_string();
  return "NAME";
}

}  // namespace

std::string Node::literal() const {
  struct Visitor {
    std::string operator()(bool b) const { return b ? "true" : "false"; }
    std::string operator()(std::int64_t i) const { return std::to_string(i); }
    std::string operator()(double x) const { return double_literal(x); }
    std::string operator()(const std::string& s) const { return quoted(s); }
    std::string operator()(const Table& t) const {
      std::string out = "{ ";
      bool first = true;
      for (const auto& [k, v] : t) out += (first ? "" : ", ") + k + " = " + v.literal(), first = false;
      return out + (t.empty() ? "}" : " }");
    }
    std::string operator()(const Array& a) const {
      std::string out = "[";
      for (std::size_t i = 0; i < a.size(); ++i) out += (i ? ", " : " ") + a[i].literal();
      return out + (a.empty() ? "]" : " ]");
    }
  };
  return std::visit(Visitor{}, value_);
}

std::string Node::shown() const {
  if (const std::string* s = as_string()) return "\"" + *s + "\"";
  if (is_table()) return "a table";
  if (is_array()) return "an array";
  return literal();
}

std::string Node::type_name() const {
  switch (value_.index()) {
    case 0: return "a boolean";
    case 1: return "an integer";
    case 2: return "a number";
    case 3: return "a string";
    case 4: return "a table";
    default: return "an array";
  }
}

std::string set_value(SpecSource& source, const std::string& key, Node value, const std::string& set_by) {
  std::vector<std::string> parts;
  std::stringstream ss(key);
  for (std::string p; std::getline(ss, p, '.');) parts.push_back(p);
  if (parts.size() < 2 || std::any_of(parts.begin(), parts.end(), [](auto& p) { return p.empty(); }))
    throw core::InputError(set_by + ": the key must be section.key (e.g. mill.speed_rpm, "
                           "materials.steel.friction, media.small.count)");
  Node* t = &source.document;
  std::string canonical;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    const std::string& p = parts[i];
    canonical += (canonical.empty() ? "" : ".") + p;
    Node* n = t->get(p);
    if (p == "media" && i == 0) {
      Array* arr = n ? n->as_array() : nullptr;
      if (!arr) throw core::InputError(set_by + ": the config has no [[media]] entries to set");
      if (parts.size() != 3) throw core::InputError(set_by + ": media keys are set as media.NAME.key or media.INDEX.key");
      const std::string& sel = parts[++i];
      Node* found = nullptr;
      std::size_t found_index = 0;
      for (std::size_t j = 0; j < arr->size(); ++j) {
        Node& m = (*arr)[j];
        if (!m.is_table()) continue;
        const Node* name = m.get("name");
        if ((name && name->as_string() && *name->as_string() == sel) || sel == std::to_string(j)) found = &m, found_index = j;
      }
      if (!found) throw core::InputError(set_by + ": no [[media]] entry named or numbered '" + sel + "'");
      canonical = "media[" + std::to_string(found_index) + "]";  // the form the reader reports keys in
      t = found;
      continue;
    }
    if (p == "lifters" && i == 0 && n && n->is_array()) {
      // [[lifters]] rows: lifters.NAME.key (or lifters.INDEX.key) sets that row's key
      Array& rows = *n->as_array();
      if (parts.size() != 3)
        throw core::InputError(set_by + ": the config has [[lifters]] rows: their keys are set as lifters.NAME.key "
                               "(e.g. lifters." + row_example(rows) + "." + parts.back() + ")");
      const std::string& sel = parts[++i];
      Node* found = nullptr;
      std::string found_name;
      for (std::size_t j = 0; j < rows.size(); ++j) {
        Node& row = rows[j];
        if (!row.is_table()) continue;
        const Node* name = row.get("name");
        const std::string* s = name ? name->as_string() : nullptr;
        if ((s && *s == sel) || sel == std::to_string(j)) found = &row, found_name = s ? *s : std::to_string(j);
      }
      if (!found) {
        std::string names;
        for (const Node& row : rows)
          if (const Node* name = row.get("name"); name && name->as_string()) names += (names.empty() ? "" : ", ") + *name->as_string();
        throw core::InputError(set_by + ": no [[lifters]] row named or numbered '" + sel + "' (rows: " + names + ")");
      }
      canonical = "lifters." + found_name;  // the form the reader reports a row's keys in
      t = found;
      continue;
    }
    if (p == "lifters" && i == 0 && parts.size() == 3 && (!n || n->is_table()))
      throw core::InputError(set_by + ": the config has " + (n ? "one [lifters] table" : "no lifters") +
                             ", not [[lifters]] rows: its keys are set as lifters.key (e.g. lifters." + parts.back() + ")");
    // a material pair's row is found in either order ("liner/steel" sets the file's [interactions."steel/liner"])
    if (!n && i == 1 && parts[0] == "interactions" && parts.size() == 3)
      if (const auto slash = p.find('/'); slash != std::string::npos)
        if (Node* reversed = t->get(p.substr(slash + 1) + "/" + p.substr(0, slash))) {
          n = reversed;
          canonical = "interactions." + p.substr(slash + 1) + "/" + p.substr(0, slash);
        }
    if (!n) n = &(*t->as_table())[p];  // a new, empty table
    if (!n->is_table()) throw core::InputError(set_by + ": '" + canonical + "' is not a table");
    t = n;
  }
  canonical += "." + parts.back();
  (*t->as_table())[parts.back()] = std::move(value);
  source.set_by[canonical] = set_by;
  // The mill speed has two forms: one set on top of the file replaces the other given in the file (both set on
  // top is still refused as "not both").
  for (const auto& [given, other] : {std::pair<std::string, std::string>{"speed_rpm", "speed_fraction_critical"},
                                     {"speed_fraction_critical", "speed_rpm"}})
    if (canonical == "mill." + given && !source.set_by.count("mill." + other))
      if (Node* mill = source.document.get("mill"); mill && mill->as_table()) mill->as_table()->erase(other);
  return canonical;
}

}  // namespace liftopt::study
