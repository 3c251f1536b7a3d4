#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <Eigen/Geometry>

#include "core/error.hpp"
#include "core/units.hpp"
#include "geometry/mesh.hpp"
#include "geometry/properties.hpp"

namespace {

using namespace liftopt;
using namespace liftopt::geometry;

MillGeometry mill_with(const LifterProfile& p, int n, double pitch = std::numeric_limits<double>::infinity()) {
  MillGeometry m;
  m.diameter_m = 0.25;
  m.length_m = 0.1;
  m.lifter_rows[0].count = n;
  m.lifter_rows[0].profile = p;
  m.lifter_rows[0].first_lifter_angle_rad = 0.1;
  m.lifter_rows[0].helical_pitch_m = pitch;
  return m;
}

// Watertight and consistently oriented; enclosed volume = pi R^2 L - n A L (A the exact exposed area, the
// same for helical bars by Cavalieri). Chords of 0.1 mm on R = 0.125 m lose about 2/3 tol / R = 0.05 % of the
// shell area (chords on a lifter's arc add a little back), and the twisted quads between the rings of a helical
// sweep cut ~0.1 %: well inside the 0.5 % required.
void expect_closed_with_volume(const MillGeometry& m) {
  const TriangleMesh mesh = mill_mesh(m);
  const MeshCheck c = check_mesh(mesh);
  EXPECT_EQ(c.boundary_edges, 0);
  EXPECT_EQ(c.non_manifold_edges, 0);
  EXPECT_EQ(c.misoriented_edges, 0);
  EXPECT_TRUE(c.watertight());
  const double want = mill_properties(m).open_volume_m3;
  EXPECT_NEAR(enclosed_volume_m3(mesh), want, 0.005 * want);
}

TEST(Mesh, PlainShellIsAClosedCylinder) { expect_closed_with_volume(mill_with(Rectangular{0.01, 0.01}, 0)); }

TEST(Mesh, EveryProfileStraightAndHelical) {
  const std::vector<LifterProfile> profiles = {Rectangular{0.012, 0.01}, Trapezoidal{0.012, 0.02, 0.008},
                                               Triangular{0.012, 0.02}, Ladder{0.012, 0.02, 4},
                                               Semicircle{0.01},        TiltedRoof{0.006, 0.006, 0.02}};
  for (const auto& p : profiles) {
    SCOPED_TRACE(std::string(profile_name(p)));
    expect_closed_with_volume(mill_with(p, 12));
    expect_closed_with_volume(mill_with(p, 8, 0.6));
  }
}

TEST(Mesh, PeriodicSliceIsClosedByEndPlanes) {
  MillGeometry m = mill_with(Rectangular{0.012, 0.01}, 12, 0.5);
  m.periodic_axial = true;
  m.length_m = 0.0255;  // seed 001's slice
  expect_closed_with_volume(m);
  const TriangleMesh mesh = mill_mesh(m);
  const int ends = mesh_end_triangles(m);
  ASSERT_GT(ends, 0);
  for (int i = 0; i < ends; ++i)
    for (int e = 0; e < 3; ++e) {
      const double z = mesh.vertices[mesh.triangles[i][e]].z();
      EXPECT_TRUE(z == 0 || z == m.length_m);
    }
}

// Outward (into the walls) orientation: the shell triangles' normals point away from the axis.
TEST(Mesh, NormalsPointOutOfTheOpenRegion) {
  const TriangleMesh mesh = mill_mesh(mill_with(Rectangular{0.012, 0.01}, 0));
  int checked = 0;
  for (const auto& t : mesh.triangles) {
    const auto &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]], &c = mesh.vertices[t[2]];
    const core::Vec3 n = (b - a).cross(c - a), mid = (a + b + c) / 3;
    if (std::abs(n.z()) < 1e-12 * n.norm()) {
      EXPECT_GT(n.x() * mid.x() + n.y() * mid.y(), 0);
      ++checked;
    } else {
      EXPECT_GT(n.z() * (mid.z() - 0.05), 0);  // lids: -z at z = 0, +z at z = L
    }
  }
  EXPECT_GT(checked, 100);
}

TEST(Mesh, OverlappingLiftersAreRejected) {
  EXPECT_THROW(mill_mesh(mill_with(Rectangular{0.01, 0.05}, 24)), core::InputError);
}

TEST(Stl, AsciiAndBinaryRoundTripTheTriangleCount) {
  const TriangleMesh mesh = mill_mesh(mill_with(Trapezoidal{0.012, 0.02, 0.008}, 6));
  const auto dir = std::filesystem::temp_directory_path() / "liftopt_geometry_stl_test";
  std::filesystem::create_directories(dir);
  const std::string ascii = (dir / "mill.stl").string(), binary = (dir / "mill_bin.stl").string();
  write_stl(ascii, mesh, true);
  write_stl(binary, mesh, false);
  std::ifstream in(ascii);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  EXPECT_EQ(text.rfind("solid liftopt_mill", 0), 0u);
  std::size_t facets = 0;
  for (std::size_t pos = 0; (pos = text.find("facet normal", pos)) != std::string::npos; ++pos) ++facets;
  EXPECT_EQ(facets, mesh.triangles.size());
  // Binary: 80-byte header, uint32 count, 50 bytes per triangle.
  EXPECT_EQ(std::filesystem::file_size(binary), 84 + 50 * mesh.triangles.size());
  std::ifstream bin(binary, std::ios::binary);
  bin.seekg(80);
  std::uint32_t count = 0;
  bin.read(reinterpret_cast<char*>(&count), 4);
  EXPECT_EQ(count, mesh.triangles.size());
  // No temporary files are left beside the results.
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 2);
  std::filesystem::remove_all(dir);
}

TEST(Stl, UnwritablePathThrowsAndLeavesNothing) {
  const TriangleMesh mesh = mill_mesh(mill_with(Rectangular{0.012, 0.01}, 4));
  const std::string path = "/nonexistent_liftopt_dir/mill.stl";
  try {
    write_stl(path, mesh);
    FAIL() << "expected a RunError";
  } catch (const core::RunError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos);
  }
  EXPECT_FALSE(std::filesystem::exists(path));
}

}  // namespace
