#pragma once
// Drawn lifter sections as files, for the reader tests: ASCII DXF written group by group (as a CAD program's R12 /
// 2000 export lays it out) and CSV text.
#include <sstream>
#include <string>
#include <vector>

namespace liftopt::test {

/// One polyline of a test drawing: (x, y, bulge) vertices in drawing units.
struct DxfPolyline {
  std::vector<std::vector<double>> vertices;
  bool closed = true;
  std::string layer = "0";
  std::string handle = "2F";
  bool lightweight = true;  ///< LWPOLYLINE; false: POLYLINE with VERTEX entities and SEQEND (R12)
};

/// An ASCII DXF with an optional $INSUNITS header and the given polylines.
inline std::string dxf_text(const std::vector<DxfPolyline>& polylines, int insunits = -1) {
  std::ostringstream s;
  s.precision(17);
  auto g = [&](int code, const auto& value) { s << code << "\n" << value << "\n"; };
  g(0, "SECTION");
  g(2, "HEADER");
  if (insunits >= 0) {
    g(9, "$INSUNITS");
    g(70, insunits);
  }
  g(0, "ENDSEC");
  g(0, "SECTION");
  g(2, "ENTITIES");
  for (const DxfPolyline& p : polylines) {
    if (p.lightweight) {
      g(0, "LWPOLYLINE");
      g(5, p.handle);
      g(8, p.layer);
      g(90, p.vertices.size());
      g(70, p.closed ? 1 : 0);
      for (const auto& v : p.vertices) {
        g(10, v[0]);
        g(20, v[1]);
        if (v.size() > 2 && v[2] != 0) g(42, v[2]);
      }
    } else {
      g(0, "POLYLINE");
      g(5, p.handle);
      g(8, p.layer);
      g(66, 1);
      g(10, 0.0);
      g(20, 0.0);
      g(30, 0.0);
      g(70, p.closed ? 1 : 0);
      for (const auto& v : p.vertices) {
        g(0, "VERTEX");
        g(8, p.layer);
        g(10, v[0]);
        g(20, v[1]);
        g(30, 0.0);
        if (v.size() > 2 && v[2] != 0) g(42, v[2]);
      }
      g(0, "SEQEND");
      g(8, p.layer);
    }
  }
  g(0, "ENDSEC");
  g(0, "EOF");
  return s.str();
}

/// A CSV outline: a header, then one `x, y[, bulge]` line per vertex.
inline std::string csv_text(const std::vector<std::vector<double>>& vertices) {
  std::ostringstream s;
  s.precision(17);
  s << "x_mm, y_mm, bulge\n";
  for (const auto& v : vertices) {
    s << v[0] << ", " << v[1];
    if (v.size() > 2) s << ", " << v[2];
    s << "\n";
  }
  return s.str();
}

}  // namespace liftopt::test
