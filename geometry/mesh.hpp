#pragma once
#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "core/frame.hpp"
#include "geometry/profiles.hpp"

namespace liftopt::geometry {

/// An indexed triangle mesh in the mill frame (m). Triangles are counter-clockwise seen from outside the
/// enclosed region, so their right-hand normals point OUT of the mill's open interior (into the walls).
struct TriangleMesh {
  std::vector<core::Vec3> vertices;
  std::vector<std::array<int, 3>> triangles;
};

/// Tessellation settings.
struct MeshOptions {
  double chord_tolerance_m = 1e-4;  ///< largest distance between a curve (shell, arc, helix) and its chords
};

/// The closed boundary of the mill's open interior (the region a ball can occupy): shell between the lifters,
/// the lifters' exposed faces (helical bars swept in slices along z) and the two lids at z = 0 and z = L.
/// A periodic slice is closed by the same two end planes, so the mesh is always watertight; a DEM code that
/// uses it as walls for a periodic slice should drop the triangles on z = 0 and z = L (see mesh_end_triangles).
/// Throws core::InputError when a lifter rises above the shell in several pieces or not at all, or lifters
/// overlap (run check_validity first).
TriangleMesh mill_mesh(const MillGeometry& mill, const MeshOptions& options = {});

/// Number of leading triangles of mill_mesh's output that lie on the end planes (both lids).
int mesh_end_triangles(const MillGeometry& mill, const MeshOptions& options = {});

/// Edge-use statistics of a mesh: closed and consistently oriented iff every edge is used exactly twice, in
/// opposite directions.
struct MeshCheck {
  int edges = 0;
  int boundary_edges = 0;      ///< used once
  int non_manifold_edges = 0;  ///< used more than twice
  int misoriented_edges = 0;   ///< used twice in the same direction
  bool watertight() const { return boundary_edges == 0 && non_manifold_edges == 0 && misoriented_edges == 0; }
};
/// Count boundary, non-manifold and misoriented edges of a mesh.
MeshCheck check_mesh(const TriangleMesh& mesh);

/// Signed volume enclosed by a closed mesh (divergence theorem), m^3; positive for mill_mesh's orientation.
double enclosed_volume_m3(const TriangleMesh& mesh);

/// Write the mesh as STL, ASCII (friendly to LIGGGHTS) or binary. Atomic: written to a temporary file next to
/// path, then renamed, so no half-written file remains on error. Throws core::RunError naming the path.
void write_stl(const std::string& path, const TriangleMesh& mesh, bool ascii = true,
               std::string_view solid_name = "liftopt_mill");

}  // namespace liftopt::geometry
