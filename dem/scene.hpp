#pragma once
#include <optional>
#include <string>
#include <vector>

#include "core/frame.hpp"
#include "dem/model.hpp"
#include "geometry/profiles.hpp"

/// What is simulated: materials, particles, walls, gravity, mill speed, contact model (plain data).
namespace liftopt::dem {

/// One sphere. Positions and velocities in the lab frame (core/frame.hpp).
struct Particle {
  double radius_m = 0;
  int material = 0;  ///< index into Scene::materials
  core::Vec3 position_m = core::Vec3::Zero();
  core::Vec3 velocity_m_s = core::Vec3::Zero();
  core::Vec3 angular_velocity_rad_s = core::Vec3::Zero();
};

/// A fixed infinite plane wall in the lab frame (tests, boxes): the open side is where normal points.
struct Plane {
  core::Vec3 point_m = core::Vec3::Zero();
  core::Vec3 normal = core::Vec3::UnitY();  ///< unit normal into the open space
  int material = 0;
};

/// The mill's walls (shell, lifters, lids) from the geometry layer, turning at Scene::mill_speed_rad_s.
struct MillWalls {
  geometry::MillGeometry geometry;
  int shell_material = 0;
  int lifter_material = 0;  ///< the lifters' material, of every row row_lifter_materials does not name
  int lid_material = 0;
  /// Each row's own material (index into Scene::materials), in geometry.lifter_rows order: a multi-row liner whose
  /// rows differ (rubber high bars, steel low ones). A contact's material is that of its lifter's row.
  std::vector<int> row_lifter_materials{};
  /// The material of row `row`.
  int row_material(std::size_t row) const {
    return row < row_lifter_materials.size() ? row_lifter_materials[row] : lifter_material;
  }
};

/// A class of grinding media placed by the filler: `count` balls, or (count = 0) as many as make up
/// `fill_fraction` of the mill volume pi R^2 L as SOLID ball volume (seed 000: 90 x 25 mm + 500 x 16 mm in the
/// 250 x 200 mm mill is 18.4 %, which the paper calls "18 % filling").
struct MediaClass {
  double diameter_m = 0;
  int material = 0;
  int count = 0;
  double fill_fraction = 0;
};

/// Everything a run needs besides its Settings.
struct Scene {
  std::vector<Material> materials;
  std::vector<Particle> particles;   ///< given particles (placed as they are)
  std::vector<MediaClass> media;     ///< further particles placed without overlap in the lower mill (needs mill)
  std::optional<MillWalls> mill;
  std::vector<Plane> planes;
  /// The interaction table: per material pair, constants that replace the mixing rule's (dem/model.hpp); at most
  /// one row per unordered pair.
  std::vector<Interaction> interactions;
  core::Vec3 gravity_m_s2 = core::Vec3(0, -9.81, 0);
  double mill_speed_rad_s = 0;       ///< counter-clockwise about +z (core/frame.hpp); 0 = at rest
  ContactModel contact = HertzMindlin{};
  bool rolling_friction = true;      ///< apply the constant directional torque model (mu_r of the materials)
  /// Periodic axial boundary [z0, z0 + length) for plane-only scenes; a mill uses geometry.periodic_axial
  /// with z in [0, L).
  std::optional<double> periodic_length_m;
  /// Problems with the scene (empty when valid): indices, radii, materials.
  std::vector<std::string> problems() const;
  /// The interaction row of the material pair (a, b) in either order, or nullptr (the mixing rule applies).
  const Interaction* interaction(int a, int b) const;
};

}  // namespace liftopt::dem
