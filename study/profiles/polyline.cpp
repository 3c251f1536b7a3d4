// The drawn bar: a closed polyline given inline (lifters.outline_mm) or read from a CSV or DXF file
// (lifters.outline_file, relative to the config's folder), in mm in the lifter frame: x along the shell with the
// leading face towards +x, y up from the shell. lifters.height_m / lifters.width_m, when given, stretch the drawing
// vertically / horizontally to that height / width, so a search can vary a drawn bar's size.
#include <cmath>
#include <filesystem>
#include <regex>

#include "core/error.hpp"
#include "core/text.hpp"
#include "study/lifter_profiles.hpp"
#include "study/outline_file.hpp"

namespace liftopt::study {

ProfileReader polyline_reader() {
  return {"polyline",
          {"height_m", "width_m", "outline_mm", "outline_file", "outline_layer"},
          {profile_points_key("lifters.outline_mm", "mm",
                              "the section as [x, y] or [x, y, bulge] vertices (or outline_file)", "polyline"),
           profile_text_key("lifters.outline_file",
                            "a CSV or DXF file holding the section, relative to the config's folder (or outline_mm)",
                            "polyline"),
           profile_text_key("lifters.outline_layer", "the DXF layer of the section's polyline (default: any layer)",
                            "polyline")},
          [](LifterTable& t) -> geometry::LifterProfile {
            geometry::Polyline p;
            const bool given = t.contains("outline_mm") || t.contains("outline_file");
            if (!t.active() && !given) return p;
            if (!t.exactly_one("outline_mm", "outline_file")) return p;
            const auto layer = t.text("outline_layer", false);
            if (t.contains("outline_mm")) {
              if (layer) t.problem("outline_layer", "names a DXF layer, but the outline is given inline (allowed: with outline_file = \"....dxf\" only)");
              const auto rows = t.rows("outline_mm", 2, 3);
              if (!rows) return p;
              for (const auto& r : *rows)
                p.vertices.push_back({core::Vec2(r[0] * 1e-3, r[1] * 1e-3), r.size() == 3 ? r[2] : 0.0});
            } else {
              const auto name = t.text("outline_file", true);
              if (!name) return p;
              if (name->empty()) {
                t.problem("outline_file", "empty file name (allowed: a .csv or .dxf file, relative to the config's folder)");
                return p;
              }
              const std::filesystem::path file(*name);
              const std::string path = file.is_absolute() || t.folder().empty()
                                           ? file.string()
                                           : (std::filesystem::path(t.folder()) / file).string();
              try {
                OutlineFileContents c = read_outline_file(path, layer);
                p = std::move(c.polyline);
                for (const std::string& n : c.notes) t.warning("outline_file", n);
                // The outline's own problems name the file, and each vertex's line where the file has them.
                for (std::string what : p.problems()) {
                  if (!c.vertex_lines.empty()) {
                    std::string lined;
                    const std::regex vertex("vertex ([0-9]+)");
                    auto it = std::sregex_iterator(what.begin(), what.end(), vertex);
                    std::size_t last = 0;
                    for (; it != std::sregex_iterator(); ++it) {
                      const std::size_t k = std::stoul((*it)[1].str());
                      lined += what.substr(last, it->position() + it->length() - last);
                      if (k < c.vertex_lines.size()) lined += " (line " + std::to_string(c.vertex_lines[k]) + ")";
                      last = it->position() + it->length();
                    }
                    what = lined + what.substr(last);
                  }
                  t.problem("outline_file", path + ": " + what);
                }
              } catch (const core::InputError& e) {
                for (const std::string& what : e.problems()) t.problem("outline_file", what);
                return p;
              }
            }
            if (t.contains("outline_mm"))
              for (const std::string& what : p.problems()) t.problem("outline_mm", what);
            const std::string field = t.contains("outline_mm") ? "outline_mm" : "outline_file";
            if (p.vertices.size() >= 3 && p.problems().empty() && p.clockwise())
              t.warning(field, "the outline runs clockwise; liftopt reads it in reverse (counter-clockwise), arcs "
                               "included");
            // Stretching: every y (x) by height_m / drawn height (width_m / drawn width). Arcs keep their bulge (the
            // included angle) between the moved end points, so a stretch of a drawing with arcs is exact only
            // when both scales are equal.
            const auto h = t.number("height_m", false);
            const auto w = t.number("width_m", false);
            if ((h || w) && p.problems().empty()) {
              const double sy = h ? *h / p.total_height_m() : 1.0, sx = w ? *w / p.base_width_m() : 1.0;
              for (auto& v : p.vertices) v.p = core::Vec2(v.p.x() * sx, v.p.y() * sy);
            }
            return p;
          }};
}

}  // namespace liftopt::study
