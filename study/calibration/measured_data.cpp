#include "study/calibration.hpp"
#include "study/keys.hpp"

#include <cerrno>
#include <cmath>
#include <fstream>
#include <limits>
#include <optional>

#include "core/error.hpp"
#include "study/calibration/detail.hpp"

namespace liftopt::study {
namespace calibration_detail {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

bool parse_double(const std::string& s, double& v) {
  try {
    std::size_t used = 0;
    v = std::stod(s, &used);
    return used == s.size() && std::isfinite(v);
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace calibration_detail

using calibration_detail::parse_double;
using calibration_detail::trim;

namespace {

/// Splits one CSV line; double-quoted fields may hold commas and "" for a quote. Returns false on an unclosed quote.
bool split_csv(const std::string& line, std::vector<std::string>& fields) {
  fields.clear();
  std::string cur;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') cur += '"', ++i;
      else if (c == '"') quoted = false;
      else cur += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      fields.push_back(trim(cur));
      cur.clear();
    } else {
      cur += c;
    }
  }
  fields.push_back(trim(cur));
  return !quoted;
}

/// A cell as the typed value its key takes (the key table says which): nullopt when it is not one. Text may be
/// double-quoted; numbers may be inf (a straight lifter's helical pitch).
std::optional<Node> cell_value(const KeyInfo& info, const std::string& text) {
  switch (info.type) {
    case KeyType::number: {
      if (text == "inf" || text == "+inf") return Node::number(std::numeric_limits<double>::infinity());
      if (text == "-inf") return Node::number(-std::numeric_limits<double>::infinity());
      double x = 0;
      if (!parse_double(text, x)) return std::nullopt;
      return Node::number(x);
    }
    case KeyType::integer: {
      char* end = nullptr;
      errno = 0;
      const long long i = std::strtoll(text.c_str(), &end, 10);
      if (text.empty() || *end != '\0' || errno == ERANGE) return std::nullopt;
      return Node::integer(i);
    }
    case KeyType::boolean:
      if (text == "true" || text == "false") return Node::boolean(text == "true");
      return std::nullopt;
    case KeyType::points: return std::nullopt;  // a point list does not fit in a cell
    case KeyType::text: {
      const bool quoted = text.size() >= 2 && text.front() == '"' && text.back() == '"';
      return Node::text(quoted ? text.substr(1, text.size() - 2) : text);
    }
  }
  return std::nullopt;
}

}  // namespace

std::vector<MeasuredSetup> read_measured_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw core::InputError(path + ": cannot open the measured-power file");
  std::vector<std::string> problems, header, fields;
  std::vector<MeasuredSetup> setups;
  int measured_col = -1, reference_col = -1, label_col = -1;
  int line_no = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_no;
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    if (!split_csv(t, fields)) {
      problems.push_back(path + ":" + std::to_string(line_no) + ": unclosed double quote");
      continue;
    }
    if (header.empty()) {
      header = fields;
      if (!header.empty() && header[0].rfind("\xEF\xBB\xBF", 0) == 0) header[0] = header[0].substr(3);  // a spreadsheet's UTF-8 mark
      for (std::size_t c = 0; c < header.size(); ++c)
        for (std::size_t k = 0; k < c; ++k)
          if (header[c] == header[k])
            problems.push_back(path + ":" + std::to_string(line_no) + ": column " + std::to_string(c + 1) + " '" + header[c] +
                               "' repeats column " + std::to_string(k + 1));
      for (int c = 0; c < static_cast<int>(header.size()); ++c) {
        const std::string& h = header[static_cast<std::size_t>(c)];
        if (h == "measured_net_power_W") measured_col = c;
        else if (h == "reference_predicted_W") reference_col = c;
        else if (h == "setup") label_col = c;
        else if (h.empty() || h.find('.') == std::string::npos)
          problems.push_back(path + ":" + std::to_string(line_no) + ": column " + std::to_string(c + 1) + " '" + h +
                             "': expected a config key such as lifters.count or media.small.count, or one of setup, "
                             "measured_net_power_W, reference_predicted_W");
      }
      if (measured_col < 0)
        problems.push_back(path + ":" + std::to_string(line_no) + ": the header has no measured_net_power_W column (the measured net power in W)");
      continue;
    }
    const std::string where = path + ":" + std::to_string(line_no);
    if (fields.size() != header.size()) {
      problems.push_back(where + ": " + std::to_string(fields.size()) + " fields, but the header has " + std::to_string(header.size()));
      continue;
    }
    MeasuredSetup s;
    s.line = line_no;
    s.label = label_col >= 0 && !fields[static_cast<std::size_t>(label_col)].empty() ? fields[static_cast<std::size_t>(label_col)]
                                                                                     : "row " + std::to_string(setups.size() + 1);
    for (std::size_t c = 0; c < fields.size(); ++c) {
      const std::string& v = fields[c];
      const int ci = static_cast<int>(c);
      if (ci == label_col) continue;
      if (ci == measured_col) {
        if (!parse_double(v, s.measured_W) || s.measured_W <= 0)
          problems.push_back(where + ": measured_net_power_W = '" + v + "': expected a power in W greater than 0");
      } else if (ci == reference_col) {
        if (!v.empty() && !parse_double(v, s.reference_predicted_W))
          problems.push_back(where + ": reference_predicted_W = '" + v + "': expected a number in W, or an empty field");
      } else if (!v.empty()) {
        const KeyInfo* info = find_key(header[c]);
        std::optional<Node> value = info ? cell_value(*info, v) : std::nullopt;
        if (!info)
          problems.push_back(where + ": column " + header[c] + ": not a config key (allowed: a key such as lifters.count or " +
                             "materials.NAME.friction, or setup, measured_net_power_W, reference_predicted_W)");
        else if (!value)
          problems.push_back(where + ": " + header[c] + " = '" + v + "': expected " +
                             (info->type == KeyType::number    ? "a number"
                              : info->type == KeyType::integer ? "an integer"
                              : info->type == KeyType::boolean ? "true or false"
                              : info->type == KeyType::points  ? "a point list, which a CSV cell cannot hold"
                                                               : "text") +
                             " (allowed: " + info->allowed() + ")");
        else
          s.values.push_back({header[c], *value});
        s.overrides.push_back(header[c] + "=" + v);
      }
    }
    setups.push_back(s);
  }
  if (header.empty()) problems.push_back(path + ": no header line (e.g. setup,lifters.count,measured_net_power_W)");
  else if (setups.empty() && problems.empty()) problems.push_back(path + ": no measured setups after the header");
  if (!problems.empty()) throw core::InputError(problems);
  return setups;
}

}  // namespace liftopt::study
