// Pictures and ParaView files: written, non-empty, of the stated pixel size, and (VTK) readable by a
// real XML parser (expat) with the right point counts, array names and values.
#include <gtest/gtest.h>

#include <array>
#include <cairo.h>
#include <cmath>
#include <cstdio>
#include <expat.h>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <regex>
#include <sstream>

#include "app/pictures.hpp"
#include "app/vtk.hpp"
#include "core/error.hpp"
#include "geometry/mesh.hpp"
#include "geometry/properties.hpp"
#include "run_liftopt.hpp"

namespace liftopt::app {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("liftopt_pictures_test_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

/// Pixel size of a PNG as cairo reads it back; {-1, -1} when it cannot be read.
std::pair<int, int> png_size(const fs::path& p) {
  cairo_surface_t* s = cairo_image_surface_create_from_png(p.c_str());
  std::pair<int, int> wh{-1, -1};
  if (cairo_surface_status(s) == CAIRO_STATUS_SUCCESS) wh = {cairo_image_surface_get_width(s), cairo_image_surface_get_height(s)};
  cairo_surface_destroy(s);
  return wh;
}

/// Fraction of a PNG's pixels that are not white (a blank picture has 0).
double inked_fraction(const fs::path& p) {
  cairo_surface_t* s = cairo_image_surface_create_from_png(p.c_str());
  if (cairo_surface_status(s) != CAIRO_STATUS_SUCCESS) {
    cairo_surface_destroy(s);
    return -1;
  }
  cairo_surface_flush(s);
  const int w = cairo_image_surface_get_width(s), h = cairo_image_surface_get_height(s), stride = cairo_image_surface_get_stride(s);
  const unsigned char* data = cairo_image_surface_get_data(s);
  long inked = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const auto px = *reinterpret_cast<const std::uint32_t*>(data + y * stride + 4 * x);
      if ((px & 0xffffffu) != 0xffffffu) ++inked;
    }
  cairo_surface_destroy(s);
  return static_cast<double>(inked) / (static_cast<double>(w) * h);
}

/// The width and height attributes of an SVG's root element, with their unit (cairo writes "pt").
std::pair<std::string, std::string> svg_size(const fs::path& p) {
  const std::string text = slurp(p);
  std::smatch m;
  const std::regex root(R"re(<svg[^>]*\swidth="([^"]+)"[^>]*\sheight="([^"]+)")re");
  if (!std::regex_search(text, m, root)) return {"", ""};
  return {m[1], m[2]};
}

/// The lab mill of seed 000: D = 250 mm, four 6 x 20 mm rectangular lifters.
geometry::MillGeometry lab_mill(int lifters = 4) {
  geometry::MillGeometry m;
  m.diameter_m = 0.25;
  m.length_m = 0.2;
  m.lifter_rows[0].count = lifters;
  m.lifter_rows[0].profile = geometry::Rectangular{0.006, 0.020};
  return m;
}

/// A few balls at known places: a column of resting balls at the bottom and one fast ball in flight.
dem::Snapshot some_balls() {
  dem::Snapshot s;
  s.time_s = 0.5;
  s.mill_angle_rad = 0.3;
  for (int k = 0; k < 5; ++k) {
    dem::ParticleState q{};
    q.x_m = 0.02f * (k - 2);
    q.y_m = -0.11f;
    q.z_m = 0.01f * k;
    q.vx_m_s = 0.1f * k;
    q.radius_m = 0.008f;
    q.material = static_cast<std::int16_t>(k % 2);
    s.particles.push_back(q);
  }
  dem::ParticleState fast{};
  fast.x_m = 0.05f, fast.y_m = 0.03f, fast.z_m = 0.1f, fast.vx_m_s = -1.2f, fast.vy_m_s = -0.5f, fast.vz_m_s = 0.25f;
  fast.wx_rad_s = 3.5f, fast.radius_m = 0.0125f;
  s.particles.push_back(fast);
  return s;
}

/// A run record with a time series and a collision spectrum but no particles (pictures need only these).
dem::RunRecord some_run() {
  dem::RunRecord r;
  r.spinup_time_s = 0.845;
  r.measured_time_s = 2.535;
  for (int k = 1; k <= 300; ++k) {
    dem::Sample s;
    s.time_s = r.measured_time_s * k / 300;
    s.power_W = 10 + std::sin(k * 0.3);
    s.kinetic_energy_J = 0.2 + 0.02 * std::cos(k * 0.2);
    r.samples.push_back(s);
  }
  r.net_power_W = {10, 0.1};
  r.kinetic_energy_J = {0.2, 0.004};
  r.collision_energy.counts[0] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
                                  0, 0, 5, 40, 300, 800, 400, 60, 3};
  r.collision_energy.counts[1] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
                                  0, 0, 0, 0, 20, 90, 50, 7};
  return r;
}

TEST(Pictures, SnapshotPngAndSvgHaveTheStatedSizeAndShowSomething) {
  const fs::path d = scratch("snapshot");
  SnapshotCaption caption{"t = 1.35 s after start-up, 71 rpm (0.8 of critical)", "test balls", speed_scale_max_m_s({some_balls()})};
  write_snapshot_picture((d / "s.png").string(), lab_mill(), some_balls(), caption);
  write_snapshot_picture((d / "s.svg").string(), lab_mill(), some_balls(), caption);
  EXPECT_EQ(png_size(d / "s.png"), std::make_pair(snapshot_width_px, snapshot_height_px));
  // The mill disc alone covers about a third of the picture; a blank or a failed draw would not.
  EXPECT_GT(inked_fraction(d / "s.png"), 0.3);
  EXPECT_EQ(svg_size(d / "s.svg"), std::make_pair(std::to_string(snapshot_width_px) + "pt", std::to_string(snapshot_height_px) + "pt"));
  EXPECT_GT(fs::file_size(d / "s.svg"), 1000u);
  // No temporary file is left beside the pictures.
  int files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(d)) ++files;
  EXPECT_EQ(files, 2);
}

TEST(Pictures, SpeedScaleRoundsTheFastestBallUp) {
  // The fastest ball of some_balls moves at |(-1.2, -0.5, 0.25)| = 1.324 m/s; the next 1-2-2.5-5 step is 2.
  EXPECT_DOUBLE_EQ(speed_scale_max_m_s({some_balls()}), 2.0);
  EXPECT_DOUBLE_EQ(speed_scale_max_m_s({}), 1.0);  // no balls: a unit bar rather than a division by zero
}

TEST(Pictures, FrameNamesAreNumberedOnlyForSeveralFrames) {
  EXPECT_EQ(frame_paths("out/mill.png", 1), std::vector<std::string>{"out/mill.png"});
  EXPECT_EQ(frame_paths("out/mill.png", 3), (std::vector<std::string>{"out/mill-000.png", "out/mill-001.png", "out/mill-002.png"}));
  EXPECT_EQ(frame_paths("mill.svg", 2), (std::vector<std::string>{"mill-000.svg", "mill-001.svg"}));
}

TEST(Pictures, TimeSeriesAndSpectrumPlots) {
  const fs::path d = scratch("plots");
  write_time_series_plot((d / "power_energy.png").string(), some_run(), "test");
  write_collision_spectrum_plot((d / "collision_spectrum.png").string(), some_run(), "test");
  write_collision_spectrum_plot((d / "empty_spectrum.png").string(), dem::RunRecord{}, "no collisions");
  EXPECT_EQ(png_size(d / "power_energy.png"), std::make_pair(time_series_width_px, time_series_height_px));
  EXPECT_EQ(png_size(d / "collision_spectrum.png"), std::make_pair(spectrum_width_px, spectrum_height_px));
  EXPECT_EQ(png_size(d / "empty_spectrum.png"), std::make_pair(spectrum_width_px, spectrum_height_px));
  EXPECT_GT(inked_fraction(d / "power_energy.png"), 0.05);
}

TEST(Pictures, LayoutPictureForEveryProfileAndAPlainShell) {
  const fs::path d = scratch("layout");
  const std::vector<geometry::LifterProfile> profiles = {
      geometry::Rectangular{0.006, 0.020}, geometry::Trapezoidal{0.010, 0.020, 0.010}, geometry::Triangular{0.010, 0.020},
      geometry::Ladder{0.010, 0.020, 3},   geometry::Semicircle{0.008},                 geometry::TiltedRoof{0.004, 0.004, 0.020}};
  for (const auto& profile : profiles) {
    geometry::MillGeometry m = lab_mill(8);
    m.lifter_rows[0].profile = profile;
    const fs::path p = d / (std::string(geometry::profile_name(profile)) + ".png");
    write_layout_picture(p.string(), m, geometry::mill_properties(m), "test");
    EXPECT_EQ(png_size(p), std::make_pair(layout_width_px, layout_height_px)) << p;
  }
  const geometry::MillGeometry plain = lab_mill(0);
  write_layout_picture((d / "plain.svg").string(), plain, geometry::mill_properties(plain), "plain");
  EXPECT_EQ(svg_size(d / "plain.svg").first, std::to_string(layout_width_px) + "pt");
}

TEST(Pictures, UnknownExtensionIsAnInputErrorAndWritesNothing) {
  const fs::path d = scratch("bad");
  try {
    write_snapshot_picture((d / "s.jpg").string(), lab_mill(), some_balls(), {});
    ADD_FAILURE() << "expected an InputError";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown picture type '.jpg' (allowed: .png, .svg)"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fs::is_empty(d));
  EXPECT_THROW(write_layout_picture((d / "missing" / "l.png").string(), lab_mill(), geometry::mill_properties(lab_mill()), ""),
               core::InputError);
}

// ------------------------------------------------------------------ VTK, read back with expat

/// A parsed XML element (enough of a DOM for these files).
struct Xml {
  std::string name;
  std::map<std::string, std::string> attributes;
  std::string text;
  std::vector<std::unique_ptr<Xml>> children;
  const Xml* child(const std::string& n) const {
    for (const auto& c : children)
      if (c->name == n) return c.get();
    return nullptr;
  }
  std::vector<const Xml*> all(const std::string& n) const {
    std::vector<const Xml*> out;
    for (const auto& c : children)
      if (c->name == n) out.push_back(c.get());
    return out;
  }
  const Xml* array(const std::string& array_name) const {
    for (const auto& c : children)
      if (c->name == "DataArray" && c->attributes.count("Name") && c->attributes.at("Name") == array_name) return c.get();
    return nullptr;
  }
  std::vector<double> numbers() const {
    std::istringstream in(text);
    std::vector<double> v;
    for (double x; in >> x;) v.push_back(x);
    return v;
  }
};

/// Parses a whole file with expat; fails the test (and returns null) on malformed XML.
std::unique_ptr<Xml> parse_xml(const fs::path& p) {
  struct State {
    std::unique_ptr<Xml> root;
    std::vector<Xml*> stack;
  } st;
  XML_Parser parser = XML_ParserCreate(nullptr);
  XML_SetUserData(parser, &st);
  XML_SetElementHandler(
      parser,
      [](void* data, const XML_Char* name, const XML_Char** attrs) {
        auto& s = *static_cast<State*>(data);
        auto node = std::make_unique<Xml>();
        node->name = name;
        for (int i = 0; attrs[i]; i += 2) node->attributes[attrs[i]] = attrs[i + 1];
        Xml* raw = node.get();
        if (s.stack.empty()) s.root = std::move(node);
        else s.stack.back()->children.push_back(std::move(node));
        s.stack.push_back(raw);
      },
      [](void* data, const XML_Char*) { static_cast<State*>(data)->stack.pop_back(); });
  XML_SetCharacterDataHandler(parser, [](void* data, const XML_Char* s, int len) {
    auto& st2 = *static_cast<State*>(data);
    if (!st2.stack.empty()) st2.stack.back()->text.append(s, static_cast<std::size_t>(len));
  });
  const std::string text = slurp(p);
  const bool ok = XML_Parse(parser, text.data(), static_cast<int>(text.size()), 1) == XML_STATUS_OK;
  if (!ok) ADD_FAILURE() << p << ":" << XML_GetCurrentLineNumber(parser) << ": " << XML_ErrorString(XML_GetErrorCode(parser));
  XML_ParserFree(parser);
  return ok ? std::move(st.root) : nullptr;
}

TEST(Vtk, FramesMillSurfaceAndCollectionReadBack) {
  const fs::path d = scratch("vtk") / "series";  // not there yet: write_vtk_series creates it
  dem::Snapshot a = some_balls(), b = some_balls();
  b.time_s = 0.75;
  b.mill_angle_rad = 1.9;
  b.particles[5].vx_m_s = 2.5f;
  const geometry::MillGeometry mill = lab_mill();
  const geometry::TriangleMesh mesh = geometry::mill_mesh(mill);
  const VtkSeries v = write_vtk_series(d.string(), {a, b}, 0.845, mesh, {"glass_big", "glass_small"});
  ASSERT_EQ(v.particle_files.size(), 2u);

  const auto pvd = parse_xml(v.collection_file);
  ASSERT_TRUE(pvd);
  EXPECT_EQ(pvd->attributes.at("type"), "Collection");
  const auto sets = pvd->child("Collection")->all("DataSet");
  ASSERT_EQ(sets.size(), 4u);  // two frames, particles and mill each
  EXPECT_EQ(sets[0]->attributes.at("file"), "particles_000.vtp");
  EXPECT_EQ(sets[3]->attributes.at("file"), "mill_001.vtp");
  // Time since the mill started: spin-up 0.845 s + 0.75 s into the window.
  EXPECT_NEAR(std::stod(sets[2]->attributes.at("timestep")), 1.595, 1e-12);
  for (const Xml* s : sets) EXPECT_TRUE(fs::exists(d / s->attributes.at("file"))) << s->attributes.at("file");

  const auto frame = parse_xml(v.particle_files[1]);
  ASSERT_TRUE(frame);
  EXPECT_EQ(frame->attributes.at("type"), "PolyData");
  const Xml* piece = frame->child("PolyData")->child("Piece");
  ASSERT_TRUE(piece);
  EXPECT_EQ(piece->attributes.at("NumberOfPoints"), "6");
  EXPECT_EQ(piece->attributes.at("NumberOfVerts"), "6");
  const Xml* pd = piece->child("PointData");
  for (const char* name : {"radius_m", "velocity_m_s", "speed_m_s", "angular_velocity_rad_s", "material"})
    EXPECT_TRUE(pd->array(name)) << name;
  const std::vector<double> pos = piece->child("Points")->child("DataArray")->numbers();
  ASSERT_EQ(pos.size(), 18u);
  EXPECT_EQ(static_cast<float>(pos[15]), b.particles[5].x_m);  // floats round-trip exactly through 9 digits
  EXPECT_EQ(static_cast<float>(pos[17]), b.particles[5].z_m);
  const std::vector<double> vel = pd->array("velocity_m_s")->numbers();
  ASSERT_EQ(vel.size(), 18u);
  EXPECT_EQ(static_cast<float>(vel[15]), 2.5f);
  // speed of ball 5: |(2.5, -0.5, 0.25)| = 2.5617...
  EXPECT_NEAR(pd->array("speed_m_s")->numbers().at(5), std::sqrt(2.5 * 2.5 + 0.25 + 0.0625), 1e-6);
  EXPECT_EQ(pd->array("material")->numbers(), (std::vector<double>{0, 1, 0, 1, 0, 0}));
  EXPECT_EQ(piece->child("Verts")->array("offsets")->numbers().back(), 6);

  const auto surface = parse_xml(v.mill_files[1]);
  ASSERT_TRUE(surface);
  const Xml* mp = surface->child("PolyData")->child("Piece");
  EXPECT_EQ(std::stoul(mp->attributes.at("NumberOfPoints")), mesh.vertices.size());
  EXPECT_EQ(std::stoul(mp->attributes.at("NumberOfPolys")), mesh.triangles.size());
  const std::vector<double> mpos = mp->child("Points")->child("DataArray")->numbers();
  ASSERT_EQ(mpos.size(), 3 * mesh.vertices.size());
  // Vertex 7 rotated by the frame's mill angle 1.9 rad about +z.
  const core::Vec3 q = mesh.vertices[7];
  EXPECT_NEAR(mpos[21], std::cos(1.9) * q.x() - std::sin(1.9) * q.y(), 1e-6);
  EXPECT_NEAR(mpos[22], std::sin(1.9) * q.x() + std::cos(1.9) * q.y(), 1e-6);
  EXPECT_NEAR(mpos[23], q.z(), 1e-6);
  const std::vector<double> conn = mp->child("Polys")->array("connectivity")->numbers();
  ASSERT_EQ(conn.size(), 3 * mesh.triangles.size());
  EXPECT_EQ(conn[3 * 5 + 2], mesh.triangles[5][2]);
}

// ------------------------------------------------------------------ through the command line

using cli_testing::Result;
Result liftopt(const std::string& args) { return cli_testing::run(args); }

std::string lab_config() { return std::string(LIFTOPT_SOURCE_DIR) + "/configs/tehran_lab_mill.toml"; }

// A tiny lab-mill run (8 + 24 balls, a quarter revolution of spin-up, one measured revolution): 3 snapshot frames,
// the plots and the VTK series. The frames must fall a third of a revolution apart, the last at the window's end.
TEST(PicturesCli, EvaluateWritesSnapshotsPlotsAndVtk) {
  const fs::path d = scratch("cli");
  const std::string tiny = " --set media.big.count=8 --set media.small.count=24 --set run.spinup_revolutions=0.25"
                           " --set run.measured_revolutions=1 --set run.threads=1 --quiet";
  const Result r = liftopt("evaluate " + lab_config() + tiny + " --snapshot " + (d / "mill.png").string() + " --snapshots 3 --plots " +
                           (d / "plots").string() + " --vtk " + (d / "vtk").string());
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* f : {"mill-000.png", "mill-001.png", "mill-002.png"})
    EXPECT_EQ(png_size(d / f), std::make_pair(snapshot_width_px, snapshot_height_px)) << f;
  EXPECT_FALSE(fs::exists(d / "mill.png"));
  EXPECT_EQ(png_size(d / "plots" / "power_energy.png"), std::make_pair(time_series_width_px, time_series_height_px));
  EXPECT_EQ(png_size(d / "plots" / "collision_spectrum.png"), std::make_pair(spectrum_width_px, spectrum_height_px));
  const auto pvd = parse_xml(d / "vtk" / "liftopt.pvd");
  ASSERT_TRUE(pvd);
  const auto sets = pvd->child("Collection")->all("DataSet");
  ASSERT_EQ(sets.size(), 6u);
  // 71 rpm: one revolution is 60/71 = 0.84507 s; spin-up 0.25 rev; frames at 0.25 + 1/3, 2/3, 1 revolution
  // (to the time step, ~1e-5 s here, and the 9 printed digits).
  const double period = 60.0 / 71;
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(std::stod(sets[2 * k]->attributes.at("timestep")), period * (0.25 + (k + 1) / 3.0), 1e-4) << k;
  const auto frame = parse_xml(d / "vtk" / "particles_002.vtp");
  ASSERT_TRUE(frame);
  EXPECT_EQ(frame->child("PolyData")->child("Piece")->attributes.at("NumberOfPoints"), "32");
  EXPECT_NE(r.output.find("wrote 3 snapshot pictures"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("wrote 3 ParaView frames (particles_NNN.vtp"), std::string::npos) << r.output;
}

// One frame (the default --snapshots) is "1 ParaView frame", as one snapshot is "1 snapshot picture" (it said
// "1 ParaView frames").
TEST(PicturesCli, EvaluateCountsOneVtkFrameInTheSingular) {
  const fs::path d = scratch("cli_one_frame");
  const Result r = liftopt("evaluate " + lab_config() + " --set media.big.count=8 --set media.small.count=24 --set run.spinup_revolutions=0.25"
                           " --set run.measured_revolutions=1 --set run.threads=1 --quiet --vtk " + (d / "vtk").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("wrote 1 ParaView frame (particles_NNN.vtp, mill_NNN.vtp) and "), std::string::npos) << r.output;
}

TEST(PicturesCli, GeometryPictureAndBadPictureOptionsBeforeAnyWork) {
  const fs::path d = scratch("cli_geometry");
  const Result ok = liftopt("geometry " + lab_config() + " --set lifters.count=8 --picture " + (d / "layout.png").string());
  ASSERT_EQ(ok.status, 0) << ok.output;
  EXPECT_EQ(png_size(d / "layout.png"), std::make_pair(layout_width_px, layout_height_px));
  const Result bad = liftopt("evaluate " + lab_config() + " --snapshot " + (d / "mill.gif").string());
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.output.find("mill.gif: unknown file extension '.gif' (allowed: .png, .svg)"), std::string::npos) << bad.output;
  const Result lonely = liftopt("evaluate " + lab_config() + " --snapshots 4");
  EXPECT_EQ(lonely.status, 2);
  EXPECT_NE(lonely.output.find("--snapshots 4: no frames are drawn without --snapshot FILE or --vtk DIR"), std::string::npos)
      << lonely.output;
  const Result zero_frames = liftopt("evaluate " + lab_config() + " --snapshot x.png --snapshots 0");
  EXPECT_EQ(zero_frames.status, 2) << zero_frames.output;
}

}  // namespace
}  // namespace liftopt::app
