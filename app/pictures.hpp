#pragma once
#include <string>
#include <vector>

#include "dem/run_record.hpp"
#include "geometry/profiles.hpp"
#include "geometry/properties.hpp"

/// The pictures a mill engineer looks at: the charge seen end-on, the time series, the collision
/// spectrum and the dimensioned lifter layout. PNG or SVG by the extension, written atomically; cairo stays in
/// the .cpp files. Pixel sizes are fixed (stated here so tests and READMEs can rely on them).
namespace liftopt::app {

inline constexpr int snapshot_width_px = 760, snapshot_height_px = 700;
inline constexpr int time_series_width_px = 900, time_series_height_px = 640;
inline constexpr int spectrum_width_px = 900, spectrum_height_px = 560;
inline constexpr int layout_width_px = 1100, layout_height_px = 620;

/// What the snapshot picture says besides the balls.
struct SnapshotCaption {
  std::string title;              ///< first line, e.g. "t = 3.38 s, 71 rpm (0.80 of critical)"
  std::string subtitle;           ///< second line (mill and charge)
  double speed_scale_max_m_s = 1; ///< top of the colour bar (the same for every frame of a series)
};

/// End view of the mill seen from +z (so the mill turns counter-clockwise in the picture, as in core/frame.hpp):
/// the shell, the lifters drawn from their exact outlines rotated by snap.mill_angle_rad (a helical bar's
/// section at mid-length), and every ball as a disc of its true radius coloured by its speed, nearest last.
void write_snapshot_picture(const std::string& path, const geometry::MillGeometry& mill, const dem::Snapshot& snap,
                            const SnapshotCaption& caption);

/// File names of a series of n frames: `path` itself for n = 1, else STEM-000.EXT ... STEM-(n-1).EXT.
std::vector<std::string> frame_paths(const std::string& path, int n);

/// The top of a speed colour bar for these frames: their fastest ball, rounded up to a 1-2-5 step.
double speed_scale_max_m_s(const std::vector<dem::Snapshot>& frames);

/// Net power (W) and kinetic energy (J) against time since the mill started turning, the spin-up shaded.
/// The samples cover the measured window only: the spin-up band says it is not sampled.
void write_time_series_plot(const std::string& path, const dem::RunRecord& run, const std::string& title);

/// Collisions per second against the energy each dissipated (log-log, the record's log bins), one line per pair kind.
void write_collision_spectrum_plot(const std::string& path, const dem::RunRecord& run, const std::string& title,
                                   const std::vector<std::string>& material_names = {});

/// The lifter layout in the mill frame (angle 0), dimensioned: shell diameter, lifter count and spacing, and one
/// lifter enlarged with its height, base width and face angles.
void write_layout_picture(const std::string& path, const geometry::MillGeometry& mill, const geometry::MillProperties& properties,
                          const std::string& title);

}  // namespace liftopt::app
