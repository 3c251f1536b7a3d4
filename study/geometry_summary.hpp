#pragma once
#include <nlohmann/json.hpp>

#include "study/spec.hpp"

/// A config's lifter layout as data: what `liftopt geometry` prints (the mill, each lifter row, the validity
/// verdict, areas, masses and angles), for programs (the Python module's geometry()).
namespace liftopt::study {

/// The layout of `config` under keys that carry their units, in the units `liftopt geometry` prints (mm, mm2,
/// deg, kg, kg/m, percent, litre), so the two can be read side by side:
/// - config, mill_diameter_mm, mill_length_mm, periodic_axial, lifter_count, valid, findings (severity, rule,
///   message);
/// - lifter_rows: one entry per row with lifters (name, count, profile, helical, helical_pitch_m (null when
///   straight), first_lifter_angle_deg and, for a valid layout, that row's lifter figures);
/// - the single [lifters] table's lifter figures at the top level (null for [[lifters]] rows, whose figures are
///   in lifter_rows, and for a plain shell), the liner's totals, open_area_mm2 and open_volume_litre.
/// Every figure is null for an invalid layout (geometry prints none), and a mass is null without a density.
nlohmann::ordered_json geometry_summary(const MillSpec& config);

}  // namespace liftopt::study
