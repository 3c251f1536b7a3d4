#include "geometry/mesh.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <unordered_map>

#include <Eigen/Geometry>

#include "core/error.hpp"
#include "core/units.hpp"
#include "geometry/exposed.hpp"

namespace liftopt::geometry {
namespace {

using core::Vec2;
using core::Vec3;

double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

// Segments for an arc of radius r spanning angle span with sagitta <= tol.
int arc_segments(double r, double span, double tol) {
  if (!(r > 0) || !(span > 0)) return 1;
  const double c = 1 - tol / r;
  const double d = c <= -1 ? core::pi : 2 * std::acos(std::max(-1.0, c));
  return std::max(1, static_cast<int>(std::ceil(span / std::max(d, 1e-6))));
}

// One row's lifter: its exposed chain walked backwards (trailing corner -> leading corner), local frame, and the
// angles of its leading and trailing corners at the shell from its centre line.
struct RowChain {
  std::vector<Vec2> chain;
  double lead = 0, trail = 0;
};

RowChain row_chain(const LifterLayout& row, double R, double tol) {
  const ExposedBoundary ex = exposed_boundary(profile_outline(row.profile), R);
  if (ex.chain_count != 1)
    throw core::InputError(row.shown_name() + ": the " + std::string(profile_name(row.profile)) +
                           " lifter rises above the shell in " + std::to_string(ex.chain_count) +
                           " pieces; a mesh needs exactly one (see check_validity)");
  RowChain rc;
  for (auto it = ex.pieces.rbegin(); it != ex.pieces.rend(); ++it) {
    if (rc.chain.empty()) rc.chain.push_back(it->end);
    if (it->is_arc) {
      const int m = arc_segments(it->radius, it->a1 - it->a0, tol);
      for (int k = m - 1; k >= 0; --k) {
        const double a = it->a0 + (it->a1 - it->a0) * k / m;
        rc.chain.push_back(it->center + it->radius * Vec2(std::cos(a), std::sin(a)));
      }
    } else {
      rc.chain.push_back(it->start);
    }
  }
  rc.lead = std::atan2(ex.pieces.front().start.x(), R - ex.pieces.front().start.y());
  rc.trail = std::atan2(ex.pieces.back().end.x(), R - ex.pieces.back().end.y());
  return rc;
}

// The open cross-section's boundary at z = 0, counter-clockwise (open region on the left), in the mill frame:
// every row's lifters in angular order, bare shell between neighbours.
std::vector<Vec2> section_loop(const MillGeometry& mill, double tol) {
  const double R = mill.radius_m();
  std::vector<Vec2> loop;
  if (mill.lifter_count() == 0) {
    const int m = std::max(3, arc_segments(R, 2 * core::pi, tol));
    for (int i = 0; i < m; ++i) loop.emplace_back(R * std::cos(2 * core::pi * i / m), R * std::sin(2 * core::pi * i / m));
    return loop;
  }
  struct Placed {
    double key, phi;  // angle from the first lifter in [0, 2 pi), and the centre-line angle itself
    int row, j;
  };
  std::vector<RowChain> chains(mill.lifter_rows.size());
  std::vector<Placed> placed;
  double ref = 0;
  bool have_ref = false;
  for (std::size_t r = 0; r < mill.lifter_rows.size(); ++r) {
    const LifterLayout& row = mill.lifter_rows[r];
    if (row.count <= 0) continue;
    chains[r] = row_chain(row, R, tol);
    if (!have_ref) ref = row.first_lifter_angle_rad, have_ref = true;
    const double step = 2 * core::pi / row.count;
    for (int j = 0; j < row.count; ++j) {
      const double phi = row.first_lifter_angle_rad + j * step;
      double key = std::fmod(phi - ref, 2 * core::pi);
      if (key < 0) key += 2 * core::pi;
      placed.push_back({key, phi, static_cast<int>(r), j});
    }
  }
  std::stable_sort(placed.begin(), placed.end(), [](const Placed& a, const Placed& b) { return a.key < b.key; });
  const int n = static_cast<int>(placed.size());
  for (int i = 0; i < n; ++i) {
    const Placed& p = placed[i];
    const Placed& q = placed[(i + 1) % n];
    const RowChain &cp = chains[p.row], &cq = chains[q.row];
    // The angle on to the next lifter; within one row the row's own spacing, so a one-row mesh is as it always was.
    const LifterLayout& row = mill.lifter_rows[p.row];
    const double ahead = q.row == p.row && (q.j == p.j + 1 || (q.j == 0 && p.j == row.count - 1))
                             ? 2 * core::pi / row.count
                             : (i + 1 < n ? q.key : q.key + 2 * core::pi) - p.key;
    if (!(ahead - (cp.lead - cq.trail) > 0))
      throw core::InputError("lifters: neighbouring lifters touch or overlap at the shell; a mesh needs bare shell between them");
    const double phi = p.phi, c = std::cos(phi), s = std::sin(phi);
    for (const Vec2& v : cp.chain) {
      const double r = R - v.y();
      loop.emplace_back(r * c - v.x() * s, r * s + v.x() * c);
    }
    // Bare shell from this lifter's leading corner to the next one's trailing corner, end points excluded.
    const double a0 = phi + cp.lead, a1 = phi + ahead + cq.trail;
    const int m = arc_segments(R, a1 - a0, tol);
    for (int k = 1; k < m; ++k) {
      const double a = a0 + (a1 - a0) * k / m;
      loop.emplace_back(R * std::cos(a), R * std::sin(a));
    }
  }
  return loop;
}

// Ear clipping of a simple CCW polygon; triangles as CCW index triples.
std::vector<std::array<int, 3>> triangulate(const std::vector<Vec2>& p) {
  const int n = static_cast<int>(p.size());
  std::vector<int> prev(n), next(n);
  for (int i = 0; i < n; ++i) prev[i] = (i + n - 1) % n, next[i] = (i + 1) % n;
  auto convex = [&](int i) { return cross(p[i] - p[prev[i]], p[next[i]] - p[i]) > 0; };
  auto in_triangle = [&](const Vec2& q, const Vec2& a, const Vec2& b, const Vec2& c) {
    return cross(b - a, q - a) >= 0 && cross(c - b, q - b) >= 0 && cross(a - c, q - c) >= 0;
  };
  std::vector<std::array<int, 3>> tris;
  int remaining = n, i = 0, stall = 0;
  while (remaining > 3 && stall <= remaining) {
    const int a = prev[i], c = next[i];
    bool ear = convex(i);
    for (int j = next[c]; ear && j != a; j = next[j]) {
      if (convex(j)) continue;  // only reflex vertices can poke into an ear
      if ((p[j] - p[a]).norm() == 0 || (p[j] - p[i]).norm() == 0 || (p[j] - p[c]).norm() == 0) continue;
      if (in_triangle(p[j], p[a], p[i], p[c])) ear = false;
    }
    if (ear) {
      tris.push_back({a, i, c});
      next[a] = c, prev[c] = a;
      --remaining;
      stall = 0;
      i = c;
    } else {
      i = next[i];
      ++stall;
    }
  }
  if (remaining > 3) throw core::RunError("mesh: ear clipping of the mill cross-section failed (not a simple polygon)");
  tris.push_back({prev[i], i, next[i]});
  return tris;
}

struct Built {
  TriangleMesh mesh;
  int end_triangles = 0;
};

Built build(const MillGeometry& mill, const MeshOptions& opt) {
  const double tol = opt.chord_tolerance_m > 0 ? opt.chord_tolerance_m : 1e-4;
  const std::vector<Vec2> loop = section_loop(mill, tol);
  const int m = static_cast<int>(loop.size());
  const double L = mill.length_m, R = mill.radius_m();
  // The rows share one pitch (check_validity: lifter_rows_pitch_mismatch), so the whole section turns as one.
  double k = 0;
  for (const LifterLayout& row : mill.lifter_rows)
    if (row.count > 0 && row.is_helical()) k = 2 * core::pi / row.helical_pitch_m;
  // A helical bar's edge turns by k dz between rings; keep that rotation's sagitta at the shell within tol.
  const int nz = k == 0 ? 1 : arc_segments(R, std::abs(k) * L, tol);
  Built b;
  auto& V = b.mesh.vertices;
  auto& T = b.mesh.triangles;
  V.reserve(static_cast<std::size_t>(m) * (nz + 1));
  for (int r = 0; r <= nz; ++r) {
    const double z = r == nz ? L : L * r / nz, c = std::cos(k * z), s = std::sin(k * z);
    for (const Vec2& q : loop) V.emplace_back(c * q.x() - s * q.y(), s * q.x() + c * q.y(), z);
  }
  const auto lid = triangulate(loop);
  for (const auto& t : lid) T.push_back({t[0], t[2], t[1]});  // z = 0: normal -z, out of the open region
  const int top = m * nz;
  for (const auto& t : lid) T.push_back({top + t[0], top + t[1], top + t[2]});  // z = L: normal +z
  b.end_triangles = static_cast<int>(T.size());
  for (int r = 0; r < nz; ++r)
    for (int i = 0; i < m; ++i) {
      const int a0 = r * m + i, b0 = r * m + (i + 1) % m, a1 = a0 + m, b1 = b0 + m;
      // Loop CCW with the open region on the left: (b0 - a0) x e_z points right, out of the open region.
      T.push_back({a0, b0, b1});
      T.push_back({a0, b1, a1});
    }
  return b;
}

}  // namespace

TriangleMesh mill_mesh(const MillGeometry& mill, const MeshOptions& options) { return build(mill, options).mesh; }

int mesh_end_triangles(const MillGeometry& mill, const MeshOptions& options) {
  return build(mill, options).end_triangles;
}

MeshCheck check_mesh(const TriangleMesh& mesh) {
  // Directed edge counts keyed by (from, to).
  std::unordered_map<std::uint64_t, int> directed;
  auto key = [](int a, int b) { return (static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint32_t>(b); };
  for (const auto& t : mesh.triangles)
    for (int e = 0; e < 3; ++e) ++directed[key(t[e], t[(e + 1) % 3])];
  MeshCheck c;
  for (const auto& [kk, count] : directed) {
    const int a = static_cast<int>(kk >> 32), b = static_cast<int>(kk & 0xffffffffu);
    const auto rev = directed.find(key(b, a));
    const int back = rev == directed.end() ? 0 : rev->second;
    if (a > b && back > 0) continue;  // counted from the other side
    ++c.edges;
    const int uses = count + back;
    if (uses == 1)
      ++c.boundary_edges;
    else if (uses > 2)
      ++c.non_manifold_edges;
    else if (count != 1 || back != 1)
      ++c.misoriented_edges;
  }
  return c;
}

double enclosed_volume_m3(const TriangleMesh& mesh) {
  double v = 0;
  for (const auto& t : mesh.triangles)
    v += mesh.vertices[t[0]].dot(mesh.vertices[t[1]].cross(mesh.vertices[t[2]]));
  return v / 6;
}

void write_stl(const std::string& path, const TriangleMesh& mesh, bool ascii, std::string_view solid_name) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  // A per-call random suffix: two writers of the same path never share a temporary file.
  const fs::path tmp = target.string() + ".tmp-" + std::to_string(std::random_device{}() % 1000000000u);
  auto fail = [&](const std::string& what) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw core::RunError("cannot write STL file '" + path + "': " + what);
  };
  {
    std::ofstream out(tmp, ascii ? std::ios::out : std::ios::out | std::ios::binary);
    if (!out) fail("cannot create " + tmp.string());
    auto normal_of = [&](const std::array<int, 3>& t) {
      const Vec3 n = (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]);
      const double l = n.norm();
      return l > 0 ? Vec3(n / l) : Vec3(0, 0, 0);
    };
    if (ascii) {
      char buf[160];
      out << "solid " << solid_name << '\n';
      for (const auto& t : mesh.triangles) {
        const Vec3 n = normal_of(t);
        std::snprintf(buf, sizeof buf, "facet normal %.9g %.9g %.9g\n  outer loop\n", n.x(), n.y(), n.z());
        out << buf;
        for (int e = 0; e < 3; ++e) {
          const Vec3& q = mesh.vertices[t[e]];
          std::snprintf(buf, sizeof buf, "    vertex %.12g %.12g %.12g\n", q.x(), q.y(), q.z());
          out << buf;
        }
        out << "  endloop\nendfacet\n";
      }
      out << "endsolid " << solid_name << '\n';
    } else {
      char header[80] = {};
      std::snprintf(header, sizeof header, "liftopt %.*s", static_cast<int>(std::min<std::size_t>(solid_name.size(), 60)),
                    solid_name.data());
      out.write(header, 80);
      const std::uint32_t count = static_cast<std::uint32_t>(mesh.triangles.size());
      out.write(reinterpret_cast<const char*>(&count), 4);  // STL is little-endian, as is every target we build for
      for (const auto& t : mesh.triangles) {
        float f[12];
        const Vec3 n = normal_of(t);
        for (int d = 0; d < 3; ++d) f[d] = static_cast<float>(n[d]);
        for (int e = 0; e < 3; ++e)
          for (int d = 0; d < 3; ++d) f[3 + 3 * e + d] = static_cast<float>(mesh.vertices[t[e]][d]);
        out.write(reinterpret_cast<const char*>(f), sizeof f);
        const std::uint16_t attr = 0;
        out.write(reinterpret_cast<const char*>(&attr), 2);
      }
    }
    out.flush();
    if (!out) fail("write error on " + tmp.string());
  }
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) fail("rename from " + tmp.string() + " failed: " + ec.message());
}

}  // namespace liftopt::geometry
