#pragma once
#include <Eigen/Core>

/// The one frame convention of liftopt, written once.
///
/// - Lab frame: x horizontal, y vertically up, z along the mill axis; gravity is (0, -g, 0).
/// - The mill axis is the z axis through the origin; the shell is the cylinder x^2 + y^2 = R^2 and the lids
///   are the planes z = 0 and z = L (or z is periodic with period L for a thin slice).
/// - The mill turns counter-clockwise seen from +z: angular velocity (0, 0, +omega), omega > 0. A shell point
///   at the bottom (0, -R) moves towards +x, so the charge is lifted on the +x side and its centre of mass
///   sits at x_cm > 0. The gravity torque of the charge about +z is then -M g x_cm; the walls must supply
///   +M g x_cm, and the drive power is P = omega * T_walls_on_charge (positive when the mill does work).
/// - Mill frame: fixed to the shell, equal to the lab frame at t = 0 and rotated by theta(t) = omega t about
///   +z. Geometry is described in the mill frame; angles are measured counter-clockwise from +x.
/// - A lifter's local 2D frame: u along the shell (counter-clockwise tangent, i.e. the direction the mill
///   moves the lifter), v radially inward from the shell point under the lifter's centre line.
///   The leading face of a lifter (the one that lifts the charge) is therefore its +u face.
namespace liftopt::core {
using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
}  // namespace liftopt::core
