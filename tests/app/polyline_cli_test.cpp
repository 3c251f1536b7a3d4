// Drawn lifter sections through the config and the command line: inline (lifters.outline_mm), CSV and DXF files
// (relative to the config's folder), each bad file with its own message and exit 2 before any DEM time, the
// design identity holding the vertices (not the file name), and a rectangle drawn as a polyline running the very
// same DEM as the built-in rectangle.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "app/config.hpp"
#include "core/error.hpp"
#include "geometry/properties.hpp"
#include "outline_files.hpp"
#include "run_liftopt.hpp"
#include "study/identity.hpp"
#include "study/outline_file.hpp"

namespace {

using liftopt::test::csv_text;
using liftopt::test::dxf_text;
using liftopt::test::DxfPolyline;
namespace fs = std::filesystem;

fs::path dir() {
  const fs::path d = fs::temp_directory_path() / ("liftopt_polyline_cli_test_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

std::string write(const std::string& name, const std::string& text) {
  const fs::path p = dir() / name;
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
  return p.string();
}

// A small mill (0.25 m) with 4 lifters whose [lifters] table ends in `lifters` (the outline keys).
std::string config(const std::string& lifters, const std::string& profile = "polyline") {
  return "[mill]\ndiameter_m = 0.25\nlength_m = 0.1\nspeed_fraction_critical = 0.7\nshell_material = \"steel\"\n\n"
         "[lifters]\ncount = 4\nprofile = \"" + profile + "\"\nmaterial = \"steel\"\n" + lifters +
         "\n[materials.steel]\ndensity_kg_m3 = 7800\nyoungs_modulus_Pa = 1e8\npoisson_ratio = 0.3\n"
         "\n[[media]]\nname = \"balls\"\ndiameter_m = 0.01\ncount = 60\nmaterial = \"steel\"\n";
}

// The rounded bar of these tests in mm: a 20 mm base, 12 mm high, leading face 4 mm in at the top, a quarter-round
// trailing top corner of 4 mm radius.
const std::vector<std::vector<double>> bar = {{-10, 0, 0}, {10, 0, 0}, {6, 12, 0}, {-6, 12, 0.41421356237309503},
                                              {-10, 8, 0}};
const char* bar_inline = "outline_mm = [[-10, 0], [10, 0], [6, 12], [-6, 12, 0.41421356237309503], [-10, 8]]\n";

std::string expect_exit_2(const std::string& cfg, const std::string& command = "geometry") {
  const cli_testing::Result r = cli_testing::run(command + " " + cfg);
  EXPECT_EQ(r.status, 2) << r.output;
  return r.output;
}

bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

TEST(PolylineConfig, InlineCsvAndDxfGiveTheSameSectionAndIdentity) {
  const std::string inline_cfg = write("inline.toml", config(bar_inline));
  write("outlines/bar.csv", csv_text(bar));
  write("outlines/bar.dxf", dxf_text({DxfPolyline{bar, true, "LIFTER", "2A"}}, 4));
  DxfPolyline r12{bar, true, "LIFTER", "2B", false};
  write("outlines/bar_r12.dxf", dxf_text({r12}));
  // The same bar drawn in metres, and in cm.
  std::vector<std::vector<double>> m = bar, cm = bar;
  for (auto& v : m) v[0] *= 1e-3, v[1] *= 1e-3;
  for (auto& v : cm) v[0] *= 0.1, v[1] *= 0.1;
  write("outlines/bar_m.dxf", dxf_text({DxfPolyline{m}}, 6));
  write("outlines/bar_cm.dxf", dxf_text({DxfPolyline{cm}}, 5));
  const auto base = liftopt::study::evaluation_identity(liftopt::app::load_config(inline_cfg));
  for (const char* file : {"outlines/bar.csv", "outlines/bar.dxf", "outlines/bar_r12.dxf", "outlines/bar_m.dxf",
                           "outlines/bar_cm.dxf"}) {
    SCOPED_TRACE(file);
    const std::string cfg = write("from_file.toml", config(std::string("outline_file = \"") + file + "\"\n"));
    liftopt::study::MillSpec spec;
    ASSERT_NO_THROW(spec = liftopt::app::load_config(cfg));
    const auto id = liftopt::study::evaluation_identity(spec);
    ASSERT_EQ(id.size(), base.size());
    // cm and m files differ from the mm ones by the unit conversion's rounding only (1e-18 m)
    for (const auto& [k, v] : base) {
      if (k.rfind("config.lifters.shape.vertex_", 0) == 0) {
        EXPECT_NEAR(std::stod(id.at(k)), std::stod(v), 1e-17) << k;
      } else {
        EXPECT_EQ(id.at(k), v) << k;
      }
    }
  }
  // The identity lists the vertices (m, with bulges), never the file name.
  EXPECT_EQ(base.at("config.lifters.shape.vertex_count"), "5");
  EXPECT_EQ(std::stod(base.at("config.lifters.shape.vertex_003_x_m")), -0.006);
  EXPECT_EQ(std::stod(base.at("config.lifters.shape.vertex_003_bulge")), 0.41421356237309503);
  for (const auto& [k, v] : base) EXPECT_FALSE(has(v, "bar.")) << k << " = " << v;
  // A renamed file with the same outline is the same physics; a moved vertex is not.
  write("outlines/renamed.csv", csv_text(bar));
  const auto renamed = liftopt::study::evaluation_identity(
      liftopt::app::load_config(write("renamed.toml", config("outline_file = \"outlines/renamed.csv\"\n"))));
  EXPECT_EQ(renamed, liftopt::study::evaluation_identity(
                         liftopt::app::load_config(write("from_csv.toml", config("outline_file = \"outlines/bar.csv\"\n")))));
  std::vector<std::vector<double>> moved = bar;
  moved[2][0] = 6.5;
  write("outlines/moved.csv", csv_text(moved));
  EXPECT_NE(renamed, liftopt::study::evaluation_identity(
                         liftopt::app::load_config(write("moved.toml", config("outline_file = \"outlines/moved.csv\"\n")))));
}

TEST(PolylineConfig, GeometryCommandPrintsTheDrawnBarAndWritesPictureAndStl) {
  write("outlines/bar.dxf", dxf_text({DxfPolyline{bar, true, "LIFTER", "2A"}}, 4));
  const std::string cfg = write("geometry.toml", config("outline_file = \"outlines/bar.dxf\"\n"));
  const std::string png = (dir() / "layout.png").string(), stl = (dir() / "bar.stl").string();
  const cli_testing::Result r = cli_testing::run("geometry " + cfg + " --picture " + png + " --stl " + stl);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(has(r.output, "4 x polyline")) << r.output;
  EXPECT_TRUE(has(r.output, "lifter height                           12            mm")) << r.output;
  EXPECT_TRUE(has(r.output, "watertight")) << r.output;
  EXPECT_GT(fs::file_size(png), 1000u);
  // Leading face from (10, 0) to (6, 12) mm: atan(4 / 12) = 18.43 deg.
  EXPECT_TRUE(has(r.output, "leading face angle (from radial)        18.43         deg")) << r.output;
}

TEST(PolylineConfig, ShippedExampleOutlinesReadAndCheck) {
  const std::string src = LIFTOPT_SOURCE_DIR;
  const auto high = liftopt::study::read_outline_file(src + "/configs/outlines/high_bar_5m.dxf");
  EXPECT_TRUE(high.polyline.problems().empty());
  EXPECT_NEAR(high.polyline.total_height_m(), 0.100, 1e-12);
  EXPECT_NEAR(high.polyline.base_width_m(), 0.180, 1e-12);
  EXPECT_NEAR(high.polyline.face_angles().leading, std::atan((90 - 35.72354) / 100.0), 1e-5);
  const auto low = liftopt::study::read_outline_file(src + "/configs/outlines/low_bar_5m.csv");
  EXPECT_TRUE(low.polyline.problems().empty());
  EXPECT_NEAR(low.polyline.total_height_m(), 0.065, 1e-12);
  EXPECT_NEAR(low.polyline.face_angles().leading, std::atan(std::tan(30 * M_PI / 180)), 1e-6);
  EXPECT_NEAR(low.polyline.face_angles().trailing, 20 * M_PI / 180, 1e-6);
  for (const char* c : {"/configs/outlines/ball_mill_5m.toml", "/configs/tehran_drawn_lifters.toml"}) {
    const cli_testing::Result r = cli_testing::run("geometry " + src + c);
    EXPECT_EQ(r.status, 0) << r.output;
    EXPECT_TRUE(has(r.output, "verdict: valid")) << r.output;
  }
  const cli_testing::Result low_run =
      cli_testing::run("geometry " + src + "/configs/outlines/ball_mill_5m.toml --set lifters.outline_file=low_bar_5m.csv");
  EXPECT_EQ(low_run.status, 0) << low_run.output;
  EXPECT_TRUE(has(low_run.output, "lifter height                           65            mm")) << low_run.output;
}

TEST(PolylineConfig, HeightAndWidthStretchTheDrawing) {
  const auto spec = liftopt::app::load_config(write("stretched.toml", config(std::string(bar_inline) + "height_m = 0.018\nwidth_m = 0.030\n")));
  const auto& p = std::get<liftopt::geometry::Polyline>(spec.lifter_rows[0].shape);
  EXPECT_NEAR(p.total_height_m(), 0.018, 1e-15);
  EXPECT_NEAR(p.base_width_m(), 0.030, 1e-15);
  EXPECT_NEAR(p.vertices[2].p.x(), 0.009, 1e-15);  // 6 mm x 1.5
  EXPECT_NEAR(p.vertices[2].p.y(), 0.018, 1e-15);  // 12 mm x 1.5
}

TEST(PolylineConfig, ClockwiseOutlineIsReadInReverseWithAWarning) {
  const auto spec = liftopt::app::load_config(
      write("cw.toml", config("outline_mm = [[-10, 8, -0.41421356237309503], [-6, 12], [6, 12], [10, 0], [-10, 0]]\n")));
  ASSERT_EQ(spec.warnings.size(), 1u);
  EXPECT_TRUE(has(spec.warnings[0], "lifters.outline_mm: the outline runs clockwise")) << spec.warnings[0];
  const auto ccw = liftopt::app::load_config(write("ccw.toml", config(bar_inline)));
  EXPECT_NEAR(liftopt::geometry::mill_properties(spec.mill_geometry()).exposed_area_m2,
              liftopt::geometry::mill_properties(ccw.mill_geometry()).exposed_area_m2, 1e-18);
}

TEST(PolylineConfig, BadInlineOutlinesNameTheKeyAndTheRule) {
  std::string out = expect_exit_2(write("bow.toml", config("outline_mm = [[-10, 0], [10, 0], [-10, 10], [10, 10]]\n")));
  EXPECT_TRUE(has(out, "[outline_self_intersects] edge 1 (vertex 1 to 2) crosses or touches edge 3 (vertex 3 to 0)")) << out;
  EXPECT_TRUE(has(out, "bow.toml:11:14: lifters.outline_mm: polyline: [outline_self_intersects]")) << out;
  write("bow.csv", "# a bow tie\nx_mm, y_mm\n-10, 0\n10, 0\n-10, 10\n10, 10\n");
  out = expect_exit_2(write("bow_csv.toml", config("outline_file = \"bow.csv\"\n")));
  EXPECT_TRUE(has(out, "bow.csv: polyline: [outline_self_intersects] edge 1 (vertex 1 (line 4) to 2) crosses or touches "
                       "edge 3 (vertex 3 (line 6) to 0)")) << out;
  EXPECT_EQ(out.find("[outline_self_intersects]"), out.rfind("[outline_self_intersects]")) << "reported twice: " << out;
  out = expect_exit_2(write("row.toml", config("outline_mm = [[-10, 0], [10, 0], [0, 10, 0.1, 4]]\n")));
  EXPECT_TRUE(has(out, "lifters.outline_mm[2]: must be a point of 2 to 3 numbers (got [0, 10, 0.1, 4]")) << out;
  out = expect_exit_2(write("word.toml", config("outline_mm = [[-10, 0], [10, \"a\"], [0, 10]]\n")));
  EXPECT_TRUE(has(out, "lifters.outline_mm[1]: not a finite number (got \"a\"")) << out;
  out = expect_exit_2(write("both.toml", config(std::string(bar_inline) + "outline_file = \"bar.csv\"\n")));
  EXPECT_TRUE(has(out, "give either lifters.outline_mm or lifters.outline_file, not both")) << out;
  out = expect_exit_2(write("neither.toml", config("")));
  EXPECT_TRUE(has(out, "lifters.outline_mm: missing required key (or give lifters.outline_file)")) << out;
  out = expect_exit_2(write("off.toml", config("outline_mm = [[-10, 3], [10, 3], [0, 10]]\n")));
  EXPECT_TRUE(has(out, "[polyline_off_shell] the lowest point is at y = 3 mm")) << out;
  out = expect_exit_2(write("layer_inline.toml", config(std::string(bar_inline) + "outline_layer = \"BAR\"\n")));
  EXPECT_TRUE(has(out, "lifters.outline_layer: names a DXF layer, but the outline is given inline")) << out;
  write("layer.csv", csv_text(bar));
  out = expect_exit_2(write("layer_csv.toml", config("outline_file = \"layer.csv\"\noutline_layer = \"BAR\"\n")));
  EXPECT_TRUE(has(out, "layer.csv: a layer (BAR) is named, but a CSV file has no layers")) << out;
  out = expect_exit_2(write("other_profile.toml", config(bar_inline, "rectangular")));
  EXPECT_TRUE(has(out, "lifters.outline_mm: not used by profile 'rectangular' (used by: polyline)")) << out;
}

TEST(PolylineConfig, BadCsvFilesEachSayWhatAndWhere) {
  write("bad/number.csv", "x_mm, y_mm\n-10, 0\n10, zero\n0, 10\n");
  write("bad/columns.csv", "-10, 0\n10, 0, 0, 7\n0, 10\n");
  write("bad/empty.csv", "# nothing here\n\n");
  write("bad/two.csv", "-10, 0\n10, 0\n");
  write("bad/not_closed_twice.csv", "-10, 0\n10, 0\n-10, 0\n");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"bad/number.csv", "number.csv:3: column 2 (y_mm): not a number (got 'zero'; allowed: a finite number in mm)"},
      {"bad/columns.csv", "columns.csv:2: 4 columns (got '10, 0, 0, 7'; allowed: x_mm, y_mm or x_mm, y_mm, bulge)"},
      {"bad/empty.csv", "empty.csv: empty outline file: no points"},
      {"bad/two.csv", "two.csv: 2 points (allowed: at least 3 vertices of a closed outline)"},
      {"bad/not_closed_twice.csv", "not_closed_twice.csv: 2 points"},
      {"bad/missing.csv", "missing.csv: cannot open the outline file"},
      {"bad/shape.svg", "shape.svg: unknown outline file type '.svg' (allowed: .csv or .dxf)"},
  };
  for (const auto& [file, message] : cases) {
    SCOPED_TRACE(file);
    const std::string out = expect_exit_2(write("bad_csv.toml", config("outline_file = \"" + file + "\"\n")), "evaluate");
    EXPECT_TRUE(has(out, "lifters.outline_file: ")) << out;
    EXPECT_TRUE(has(out, message)) << out;
    EXPECT_FALSE(has(out, "settl")) << out;  // refused before any DEM time
  }
}

TEST(PolylineConfig, BadDxfFilesEachSayWhatAndWhere) {
  DxfPolyline open_bar{bar, false, "LIFTER", "3C"};
  DxfPolyline crossing{{{-10, 0}, {10, 0}, {-10, 10}, {10, 10}}, true, "LIFTER", "4D"};
  write("bad/open.dxf", dxf_text({open_bar}, 4));
  write("bad/crossing.dxf", dxf_text({crossing}, 4));
  write("bad/inches.dxf", dxf_text({DxfPolyline{bar}}, 1));
  write("bad/feet.dxf", dxf_text({DxfPolyline{bar}}, 2));
  write("bad/none.dxf", dxf_text({}, 4));
  write("bad/two.dxf", dxf_text({DxfPolyline{bar, true, "LIFTER", "A1"}, DxfPolyline{bar, true, "HATCH", "A2"}}, 4));
  write("bad/empty.dxf", "");
  write("bad/not.dxf", "x, y\n1, 2\n");
  write("bad/binary.dxf", std::string("AutoCAD Binary DXF\r\n\x1a\0", 22));
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"bad/open.dxf", "open.dxf:15: LWPOLYLINE (handle 3C, layer LIFTER): an open polyline"},
      {"bad/crossing.dxf", "[outline_self_intersects] edge 1 (vertex 1 to 2) crosses or touches edge 3 (vertex 3 to 0)"},
      {"bad/inches.dxf", "inches.dxf: header $INSUNITS = 1 (inches) is not supported (allowed: 0 unitless or 4 millimetres"},
      {"bad/feet.dxf", "feet.dxf: header $INSUNITS = 2 (feet) is not supported"},
      {"bad/none.dxf", "none.dxf: no LWPOLYLINE or POLYLINE (allowed: exactly one closed polyline, the lifter's section)"},
      {"bad/two.dxf", "two.dxf: 2 polylines (allowed: exactly one, the lifter's section; or name its layer with lifters.outline_layer)"},
      {"bad/empty.dxf", "empty.dxf: empty file"},
      {"bad/not.dxf", "not.dxf: not a DXF file"},
      {"bad/binary.dxf", "binary.dxf: a binary DXF"},
  };
  for (const auto& [file, message] : cases) {
    SCOPED_TRACE(file);
    const std::string out = expect_exit_2(write("bad_dxf.toml", config("outline_file = \"" + file + "\"\n")), "evaluate");
    EXPECT_TRUE(has(out, message)) << out;
    EXPECT_FALSE(has(out, "settl")) << out;
  }
  // The two polylines are listed with their lines and layers, and a layer picks one.
  std::string out = expect_exit_2(write("two.toml", config("outline_file = \"bad/two.dxf\"\n")));
  EXPECT_TRUE(has(out, "two.dxf:15: LWPOLYLINE (handle A1, layer LIFTER): one of them")) << out;
  EXPECT_TRUE(has(out, "LWPOLYLINE (handle A2, layer HATCH): one of them")) << out;
  const cli_testing::Result picked =
      cli_testing::run("geometry " + write("layer.toml", config("outline_file = \"bad/two.dxf\"\noutline_layer = \"LIFTER\"\n")));
  EXPECT_EQ(picked.status, 0) << picked.output;
  out = expect_exit_2(write("no_layer.toml", config("outline_file = \"bad/two.dxf\"\noutline_layer = \"BARS\"\n")));
  EXPECT_TRUE(has(out, "no LWPOLYLINE or POLYLINE on layer BARS (polylines on other layers: LIFTER HATCH)")) << out;
}

// A rectangle drawn as its corners is the built-in rectangle: the same outline, so the same DEM run, bit for bit.
TEST(PolylineCli, EvaluateOfADrawnRectangleIsTheBuiltInRectangleBitForBit) {
  const std::string run = "\n[run]\nspinup_revolutions = 0\nmeasured_revolutions = 0.05\nallow_energy_mismatch = true\n";
  const std::string rect = write("rect.toml", config("height_m = 0.012\nwidth_m = 0.010\n", "rectangular") + run);
  const std::string drawn = write("drawn.toml", config("outline_mm = [[-5, 0], [5, 0], [5, 12], [-5, 12]]\n") + run);
  const std::string ja = (dir() / "rect.json").string(), jb = (dir() / "drawn.json").string();
  const cli_testing::Result a = cli_testing::run("evaluate " + rect + " --quiet --json " + ja);
  const cli_testing::Result b = cli_testing::run("evaluate " + drawn + " --quiet --json " + jb);
  ASSERT_EQ(a.status, 0) << a.output;
  ASSERT_EQ(b.status, 0) << b.output;
  auto read = [](const std::string& p) {
    std::ifstream in(p);
    return nlohmann::json::parse(in);
  };
  nlohmann::json x = read(ja), y = read(jb);
  // Every figure, time series, spectrum and lifter load, to the last bit; only the config (the profile's name and
  // fields) and the wall-clock figures may differ.
  int compared = 0;
  for (const auto& [k, v] : x.items()) {
    if (k == "config" || k.find("wall_seconds") != std::string::npos || k.find("per_second") != std::string::npos) continue;
    ++compared;
    EXPECT_EQ(v.dump(), y[k].dump()) << k;
  }
  EXPECT_GT(compared, 30);
  EXPECT_EQ(x["net_power_W"].dump(), y["net_power_W"].dump());
}

}  // namespace
