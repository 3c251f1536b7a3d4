#include "study/outline_file.hpp"

#include <dl_creationadapter.h>
#include <dl_dxf.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include "core/error.hpp"
#include "core/text.hpp"

namespace liftopt::study {
namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r\n") - b + 1);
}

bool parse_number(const std::string& text, double& x) {
  const std::string s = trim(text);
  if (s.empty()) return false;
  const char* first = s.data() + (s.front() == '+' ? 1 : 0);
  const auto [end, ec] = std::from_chars(first, s.data() + s.size(), x);
  return ec == std::errc() && end == s.data() + s.size() && std::isfinite(x);
}

std::string num(double x) { return core::format_general(x, 10); }

// A last vertex that repeats the first closes the loop a second time: drop it (the outline closes itself).
bool drop_closing_repeat(std::vector<geometry::PolylineVertex>& v) {
  if (v.size() < 2 || !((v.back().p - v.front().p).norm() <= 1e-9)) return false;
  v.pop_back();
  return true;
}

}  // namespace

OutlineFileContents read_outline_csv(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw core::InputError(path + ": cannot open the outline file (allowed: a readable CSV file)");
  OutlineFileContents out;
  std::vector<std::string> problems;
  std::vector<int> lines;
  std::string line;
  int line_no = 0;
  bool seen_data_line = false;
  while (std::getline(in, line)) {
    ++line_no;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    if (trim(line).empty()) continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) cells.push_back(trim(cell));
    if (!line.empty() && trim(line).back() == ',') cells.push_back("");
    const std::string where = path + ":" + std::to_string(line_no);
    std::vector<double> x(cells.size(), 0.0);
    bool numeric = true;
    for (std::size_t c = 0; c < cells.size(); ++c) numeric = numeric && parse_number(cells[c], x[c]);
    const bool first = !seen_data_line;
    seen_data_line = true;
    // A first line of words (x_mm, y_mm, bulge) is a header.
    if (first && !numeric &&
        std::none_of(cells.begin(), cells.end(), [](const std::string& c) {
          double d;
          return parse_number(c, d);
        }))
      continue;
    if (cells.size() < 2 || cells.size() > 3) {
      problems.push_back(where + ": " + std::to_string(cells.size()) + " column" + (cells.size() == 1 ? "" : "s") +
                         " (got '" + trim(line) + "'; allowed: x_mm, y_mm or x_mm, y_mm, bulge)");
      continue;
    }
    static const char* column_name[] = {"x_mm", "y_mm", "bulge"};
    bool ok = true;
    for (std::size_t c = 0; c < cells.size(); ++c)
      if (!parse_number(cells[c], x[c])) {
        problems.push_back(where + ": column " + std::to_string(c + 1) + " (" + column_name[c] + "): not a number (got '" +
                           cells[c] + "'; allowed: a finite number" + (c < 2 ? " in mm" : "") + ")");
        ok = false;
      }
    if (!ok) continue;
    out.polyline.vertices.push_back({geometry::PolylineVertex{core::Vec2(x[0] * 1e-3, x[1] * 1e-3), cells.size() == 3 ? x[2] : 0.0}});
    lines.push_back(line_no);
  }
  if (!problems.empty()) throw core::InputError(problems);
  if (line_no == 0 || !seen_data_line)
    throw core::InputError(path + ": empty outline file: no points (allowed: one vertex x_mm, y_mm[, bulge] per line, at least 3)");
  if (drop_closing_repeat(out.polyline.vertices)) {
    out.notes.push_back(path + ":" + std::to_string(lines.back()) + ": the last vertex repeats the first; dropped (the outline closes itself)");
    lines.pop_back();
  }
  out.vertex_lines = lines;
  if (out.polyline.vertices.size() < 3)
    throw core::InputError(path + ": " + std::to_string(out.polyline.vertices.size()) +
                           " point" + (out.polyline.vertices.size() == 1 ? "" : "s") + " (allowed: at least 3 vertices of a closed outline)");
  return out;
}

namespace {

// One polyline entity as dxflib reports it.
struct DxfPolyline {
  bool closed = false;
  std::string layer;
  int handle = 0;
  int line = 0;  // of its entity start, from our own scan
  std::string kind;  // LWPOLYLINE or POLYLINE
  bool planar = true;  // its extrusion direction is +-z
  double extrusion_z = 1;
  std::vector<geometry::PolylineVertex> vertices;
};

// Collects the polylines and the header's $INSUNITS; every other entity is counted and ignored.
class DxfCollector final : public DL_CreationAdapter {
 public:
  void addPolyline(const DL_PolylineData& d) override {
    DxfPolyline p;
    p.closed = (d.flags & 1) != 0;
    p.layer = getAttributes().getLayer();
    p.handle = getAttributes().getHandle();
    double dir[3] = {0, 0, 1};
    if (DL_Extrusion* e = getExtrusion()) e->getDirection(dir);
    p.planar = std::abs(dir[0]) < 1e-12 && std::abs(dir[1]) < 1e-12 && dir[2] != 0;
    p.extrusion_z = dir[2];
    // A POLYLINE's mesh flags (16: 3D mesh, 64: polyface) are not a section outline.
    if (d.flags & (8 | 16 | 64)) p.planar = false;
    polylines.push_back(p);
    open_ = true;
  }
  void addVertex(const DL_VertexData& d) override {
    if (!open_ || polylines.empty()) return;
    polylines.back().vertices.push_back({core::Vec2(d.x, d.y), d.bulge});
  }
  void endSequence() override { open_ = false; }
  void setVariableInt(const std::string& key, int value, int) override {
    if (key == "$INSUNITS") insunits = value;
  }
  std::vector<DxfPolyline> polylines;
  std::optional<int> insunits;

 private:
  bool open_ = false;
};

std::string insunits_name(int u) {
  static const char* names[] = {"unitless", "inches", "feet", "miles", "millimetres", "centimetres", "metres",
                                "kilometres", "microinches", "mils", "yards", "angstroms", "nanometres", "microns",
                                "decimetres", "decametres", "hectometres", "gigametres", "astronomical units",
                                "light years", "parsecs"};
  if (u >= 0 && u < static_cast<int>(std::size(names))) return names[u];
  return "not a unit code";
}

}  // namespace

OutlineFileContents read_outline_dxf(const std::string& path, const std::optional<std::string>& layer) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw core::InputError(path + ": cannot open the outline file (allowed: a readable DXF file)");
  // Our own pass over the group pairs: dxflib reads anything without complaint and tells no line numbers, so the
  // file is checked to be an ASCII DXF here, and the line of each polyline entity is noted for the messages.
  std::vector<std::string> text;
  for (std::string l; std::getline(in, l);) text.push_back(trim(l));
  if (std::all_of(text.begin(), text.end(), [](const std::string& l) { return l.empty(); }))
    throw core::InputError(path + ": empty file (allowed: an ASCII DXF drawing with one closed polyline)");
  if (!text.empty() && text[0].rfind("AutoCAD Binary DXF", 0) == 0)
    throw core::InputError(path + ": a binary DXF (allowed: an ASCII DXF; save it as ASCII DXF, e.g. R12 or 2000 ASCII)");
  std::size_t first = 0;
  while (first < text.size() && text[first].empty()) ++first;
  while (first + 1 < text.size() && text[first] == "999") first += 2;  // comments before the first section
  bool dxf = first + 1 < text.size() && text[first] == "0" && text[first + 1] == "SECTION";
  std::vector<int> entity_lines;
  for (std::size_t i = first; dxf && i + 1 < text.size(); i += 2) {
    int code = 0;
    const auto [end, ec] = std::from_chars(text[i].data(), text[i].data() + text[i].size(), code);
    if (ec != std::errc() || end != text[i].data() + text[i].size()) {
      if (i + 2 >= text.size() && text[i] == "EOF") break;
      throw core::InputError(path + ":" + std::to_string(i + 1) + ": not a DXF group code (got '" + core::printable(text[i]) +
                             "'; allowed: an integer code on every other line of an ASCII DXF)");
    }
    if (code == 0 && (text[i + 1] == "LWPOLYLINE" || text[i + 1] == "POLYLINE")) entity_lines.push_back(static_cast<int>(i + 1));
  }
  if (!dxf)
    throw core::InputError(path + ": not a DXF file (its first group is not '0 / SECTION'; allowed: an ASCII DXF drawing)");

  DxfCollector c;
  DL_Dxf reader;
  if (!reader.in(path, &c)) throw core::InputError(path + ": cannot read the DXF file");
  for (std::size_t i = 0; i < c.polylines.size() && i < entity_lines.size(); ++i) {
    c.polylines[i].line = entity_lines[i];
    c.polylines[i].kind = text[entity_lines[i]];
  }
  auto name = [&](const DxfPolyline& p) {
    std::ostringstream s;
    s << path << ":" << p.line << ": " << (p.kind.empty() ? "POLYLINE" : p.kind) << " (handle " << std::uppercase
      << std::hex << p.handle << std::dec << ", layer " << p.layer << ")";
    return s.str();
  };

  double scale = 1e-3;  // mm
  const int units = c.insunits.value_or(0);
  if (units == 5) scale = 1e-2;
  else if (units == 6) scale = 1.0;
  else if (units != 0 && units != 4)
    throw core::InputError(path + ": header $INSUNITS = " + std::to_string(units) + " (" + insunits_name(units) +
                           ") is not supported (allowed: 0 unitless or 4 millimetres, read as mm; 5 centimetres; 6 metres)");

  std::vector<const DxfPolyline*> candidates;
  for (const DxfPolyline& p : c.polylines)
    if (!layer || p.layer == *layer) candidates.push_back(&p);
  const std::string on_layer = layer ? " on layer " + *layer : "";
  if (candidates.empty()) {
    std::string also;
    if (layer && !c.polylines.empty()) {
      also = " (polylines on other layers:";
      for (const DxfPolyline& p : c.polylines) also += " " + p.layer;
      also += ")";
    }
    throw core::InputError(path + ": no LWPOLYLINE or POLYLINE" + on_layer + also +
                           " (allowed: exactly one closed polyline, the lifter's section)");
  }
  if (candidates.size() > 1) {
    std::vector<std::string> problems{path + ": " + std::to_string(candidates.size()) + " polylines" + on_layer +
                                      " (allowed: exactly one, the lifter's section" +
                                      (layer ? std::string(")") : std::string("; or name its layer with lifters.outline_layer)"))};
    for (const DxfPolyline* p : candidates) problems.push_back(name(*p) + ": one of them");
    throw core::InputError(problems);
  }
  const DxfPolyline& p = *candidates.front();
  if (!p.planar)
    throw core::InputError(name(p) + ": not a flat polyline in the drawing's XY plane (allowed: a 2D polyline, "
                           "extrusion direction (0, 0, 1))");
  OutlineFileContents out;
  out.polyline.vertices = p.vertices;
  const bool repeated = drop_closing_repeat(out.polyline.vertices);
  if (!p.closed && !repeated)
    throw core::InputError(name(p) + ": an open polyline: its last vertex (" + num(p.vertices.empty() ? 0 : p.vertices.back().p.x()) +
                           ", " + num(p.vertices.empty() ? 0 : p.vertices.back().p.y()) +
                           ") is not its first (allowed: a closed polyline; set 'Closed' in the CAD program)");
  if (repeated)
    out.notes.push_back(name(p) + ": the last vertex repeats the first; dropped (the outline closes itself)");
  for (auto& v : out.polyline.vertices) {
    v.p *= scale;
    // A polyline seen from below (extrusion (0, 0, -1)) has its x mirrored in the world frame, and its arcs turn
    // the other way.
    if (p.extrusion_z < 0) v.p.x() = -v.p.x(), v.bulge = -v.bulge;
  }
  if (out.polyline.vertices.size() < 3)
    throw core::InputError(name(p) + ": " + std::to_string(out.polyline.vertices.size()) +
                           " vertices (allowed: at least 3)");
  return out;
}

OutlineFileContents read_outline_file(const std::string& path, const std::optional<std::string>& layer) {
  std::string ext;
  if (const auto dot = path.rfind('.'); dot != std::string::npos && path.find('/', dot) == std::string::npos)
    ext = path.substr(dot + 1);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  if (ext == "csv") {
    if (layer) throw core::InputError(path + ": a layer (" + *layer + ") is named, but a CSV file has no layers (allowed: a layer with a DXF file only)");
    return read_outline_csv(path);
  }
  if (ext == "dxf") return read_outline_dxf(path, layer);
  throw core::InputError(path + ": unknown outline file type '." + ext + "' (allowed: .csv or .dxf)");
}

}  // namespace liftopt::study
