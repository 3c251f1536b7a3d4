#pragma once
#include <optional>
#include <string>
#include <vector>

#include "geometry/profiles/polyline.hpp"

/// Lifter sections drawn outside liftopt: a CSV point list or a DXF drawing, read into a geometry::Polyline
/// (metres, the lifter frame: x along the shell with the leading face towards +x, y up from the shell).
namespace liftopt::study {

/// What a file held: the section, and remarks worth a warning (a closing vertex dropped, a layer chosen).
struct OutlineFileContents {
  geometry::Polyline polyline;
  std::vector<std::string> notes;
  std::vector<int> vertex_lines;  ///< the file line of each vertex (CSV; empty for DXF)
};

/// A CSV outline: one vertex per line, `x, y` in mm or `x, y, bulge` (the DXF bulge of the edge to the next
/// vertex); `#` starts a comment; the first line may be a header (x_mm, y_mm[, bulge]). A last vertex equal to
/// the first is dropped (the outline closes itself). Throws core::InputError with every bad line as
/// `FILE:LINE: what (got ...; allowed ...)`: a bad number, a wrong column count, an empty file, fewer than 3 points.
OutlineFileContents read_outline_csv(const std::string& path);

/// A DXF outline (ASCII DXF, read with dxflib): exactly one closed LWPOLYLINE or POLYLINE (VERTEX bulges kept) in
/// the drawing's XY plane, on `layer` when one is named. Units from the header's $INSUNITS: absent or 0
/// (unitless) and 4 are mm, 5 cm, 6 m; any other unit is refused. Throws core::InputError naming the file and the
/// entity's line, handle and layer: not a DXF, empty, no polyline, several, open, unsupported units.
OutlineFileContents read_outline_dxf(const std::string& path, const std::optional<std::string>& layer = std::nullopt);

/// read_outline_csv or read_outline_dxf by the file's extension (.csv, .dxf; any case); another extension is an
/// input error.
OutlineFileContents read_outline_file(const std::string& path, const std::optional<std::string>& layer = std::nullopt);

}  // namespace liftopt::study
